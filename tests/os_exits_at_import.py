"""A model module that calls os._exit(0) when imported (as a wrapped library's STOP would)."""

import os

os._exit(0)
