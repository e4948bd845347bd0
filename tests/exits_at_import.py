"""A model module that calls sys.exit(0) when imported (`verify --model exits_at_import:f`)."""

import sys

sys.exit(0)
