"""The command line's exit codes, in one place (no imports: `python -m compare` reads them
before anything else is loaded).

0 ok; 1 a run or a rung failed, or no run of a study succeeded; 2 bad input (one line
naming it); 3 a file cannot be written (the last complete file stays); 130 interrupted.
"""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_STORE_WRITE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
