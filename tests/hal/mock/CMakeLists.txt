# The mock backend (scripted faults for the loop's tests).
sketchbot_test(NAME hal_mock SOURCES mock_backend_test.cpp DEPS sketchbot::hal_backends)
