import sys

from .cli import main

# Guarded: process-pool workers (spawn) import this module without running the CLI.
if __name__ == "__main__":
    sys.exit(main())
