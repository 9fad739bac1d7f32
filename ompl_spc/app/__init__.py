"""The application: JSON formats and files, the command line, demos and figures."""
