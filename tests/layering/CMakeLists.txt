# The layering of docs/architecture.md: every link and include of our libraries is allowed
# (the configure step already refuses forbidden links), and the checker finds each of the eight
# violations planted in tests/layering/bad/ (three links, four includes, one of the programs').
add_test(NAME layering
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -DLINKS=${CMAKE_BINARY_DIR}/layering-links.txt
                 -P ${PROJECT_SOURCE_DIR}/toolchain/check-layering.cmake)
add_test(NAME layering_catches_violations
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/bad
                 -DLINKS=${CMAKE_CURRENT_SOURCE_DIR}/bad/links.txt
                 -P ${PROJECT_SOURCE_DIR}/toolchain/check-layering.cmake)
set_tests_properties(
  layering_catches_violations
  PROPERTIES PASS_REGULAR_EXPRESSION
             "layering: 8 violation.*rt' links 'hal_backends'.*kinematics' links 'config'.*vision_plan' links 'rt'.*kinematics/src/bad.cpp: includes \"sketchbot/config/robot_config.hpp\".*rt/src/bad.cpp: includes \"common/cli_support.hpp\".*rt/src/bad.cpp: includes \"sketchbot/hal/loopback/loopback_backend.hpp\".*vision/src/bad.cpp: includes \"sketchbot/rt/loop.hpp\".*rt/src/bad.cpp: includes a header of the programs")

