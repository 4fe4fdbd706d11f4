# The YAML reader and the set-up loader.
sketchbot_test(NAME config SOURCES yaml_reader_test.cpp loader_test.cpp
               DEPS sketchbot::hal_backends sketchbot::motion)
