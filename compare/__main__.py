import os
import sys

from compare.cli.interrupts import EXIT_INTERRUPTED, install

install()  # before the tool's imports: Ctrl-C during start-up is an interrupt, not a traceback
try:
    from compare.cli import main

    code = main()
except KeyboardInterrupt:
    print("interrupted", file=sys.stderr)
    code = EXIT_INTERRUPTED
except BrokenPipeError:
    # The reader went away (e.g. `| head`): not an error of ours, and no traceback.
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    code = 1
sys.exit(code)
