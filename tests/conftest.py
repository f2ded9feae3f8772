"""Suite-wide set-up."""

import signal

# A test runner started in the background by a non-interactive shell (`cmd &`) inherits
# SIGINT as ignored, and an ignored signal stays ignored across exec: the Ctrl-C tests'
# child processes would never see their SIGINT. Catching it here makes every child start
# with the default disposition (handlers reset on exec), as it would from a terminal.
signal.signal(signal.SIGINT, signal.default_int_handler)
