import errno
import os
import sys

from compare.cli.exits import EXIT_INTERRUPTED, EXIT_STORE_WRITE
from compare.cli.interrupts import install

# Output that cannot be written (stdout on a full disk, a device error, a stdout closed):
# exit 3, one line.
NO_ROOM = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS, errno.EBADF)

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
# What a model prints at exit (its atexit handlers, a C library's) goes to stderr: stdout
# holds the command's output only (`--json` parses).
try:
    sys.stdout.flush()
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    sys.stdout = sys.stderr
except (OSError, ValueError):  # no stdout to flush or redirect: nothing can reach it
    pass
sys.exit(code)
