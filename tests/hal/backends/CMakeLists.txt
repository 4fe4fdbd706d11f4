# The registry and the factory: every row, and every backend's cycle without allocation.
sketchbot_test(NAME hal_backends SOURCES registry_test.cpp backend_alloc_test.cpp
               DEPS sketchbot::hal_backends sketchbot_test_alloc)
