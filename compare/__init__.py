"""The sweep engine and command line of the fire-truck OAT study."""
