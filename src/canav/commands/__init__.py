"""One module per ``canav`` sub-command, each exposing a click command named ``command``."""
