# Header only, the standard library alone: Result (value or message) and the SPSC ring.
sketchbot_library(NAME core)
