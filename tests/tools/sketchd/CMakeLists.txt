# sketchd's parts: its command line, --resume, the set-up file edits and the live page.
set(_view_tests "")
if(SKETCHBOT_WITH_VIEW)
  set(_view_tests live_view_test.cpp)
endif()
sketchbot_test(NAME sketchd SOURCES sketchd_cli_test.cpp resume_test.cpp yaml_edit_test.cpp
                                    ${_view_tests}
               DEPS sketchbot_sketchd_cli)
if(SKETCHBOT_WITH_VIEW)
  target_link_libraries(test_sketchd PRIVATE PkgConfig::HTTPLIB)
endif()
