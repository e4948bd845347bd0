import errno
import os
import sys

from compare.cli.exits import EXIT_INTERRUPTED, EXIT_STORE_WRITE
from compare.cli.interrupts import install

# Output that cannot be written (stdout on a full disk, a device error): exit 3, one line.
NO_ROOM = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS)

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
except OSError as exc:
    if exc.errno not in NO_ROOM:
        raise
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing more to flush
    print(f"error: cannot write the output: {exc.strerror}", file=sys.stderr)
    code = EXIT_STORE_WRITE
sys.exit(code)
