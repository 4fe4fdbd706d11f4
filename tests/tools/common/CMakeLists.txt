# What the programs share (tools/common): the flags table.
sketchbot_test(NAME tools_common SOURCES flags_test.cpp DEPS sketchbot_toolsupport)
