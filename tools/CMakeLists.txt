# The programs users run, and the command-line and reporting code they share. Libraries do
# not include anything from here (docs/architecture.md).
add_library(sketchbot_toolsupport STATIC common/cli_support.cpp common/flags.cpp
                                        common/latency_plot.cpp common/yaml_edit.cpp)
target_include_directories(sketchbot_toolsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sketchbot_toolsupport PUBLIC sketchbot::hal_setup sketchbot::config sketchbot::core
                      PRIVATE sketchbot::rt sketchbot_defaults)
# Bring-up (clock, backend, signals): the programs that move the arm; it links every backend.
add_library(sketchbot_bringup STATIC common/bring_up.cpp)
target_link_libraries(sketchbot_bringup PUBLIC sketchbot_toolsupport sketchbot::hal_backends
                      PRIVATE sketchbot_defaults)

# sketchd's command line, run and reports: a library, so its tests link what sketchd runs.
add_library(sketchbot_sketchd_cli STATIC sketchd/sketchd_cli.cpp sketchd/sketchd_run.cpp sketchd/resume.cpp
                                        sketchd/run_plan.cpp sketchd/run_report.cpp)
target_include_directories(sketchbot_sketchd_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sketchbot_sketchd_cli PUBLIC sketchbot::rt sketchbot::hal_backends
                      sketchbot_bringup PRIVATE sketchbot_defaults)
target_compile_definitions(sketchbot_sketchd_cli PRIVATE SKETCHBOT_VERSION="${PROJECT_VERSION}")
if(SKETCHBOT_WITH_VIEW)
  target_sources(sketchbot_sketchd_cli PRIVATE sketchd/live_view.cpp)
  target_link_libraries(sketchbot_sketchd_cli PRIVATE PkgConfig::HTTPLIB)
  target_compile_definitions(sketchbot_sketchd_cli PUBLIC SKETCHBOT_HAVE_VIEW)
endif()

sketchbot_executable(NAME sketchd SOURCES sketchd.cpp DEPS sketchbot_sketchd_cli)
sketchbot_executable(NAME sketch-kin SOURCES sketch_kin.cpp
                     DEPS sketchbot::motion sketchbot_toolsupport)
# The identification's fits: plain math on records, a library so their tests link them.
add_library(sketchbot_identify_fit STATIC identify/identify_fit.cpp)
target_include_directories(sketchbot_identify_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sketchbot_identify_fit PUBLIC Eigen3::Eigen PRIVATE sketchbot_defaults)
sketchbot_executable(NAME sketch-calibrate SOURCES sketch_calibrate.cpp sketch_calibrate_teach.cpp sketch_calibrate_teach_fit.cpp
                     identify/identify.cpp identify/identify_rig.cpp
                     DEPS sketchbot::kinematics sketchbot::motion sketchbot_bringup
                     sketchbot_identify_fit sketchbot::hal_nao sketchbot::rt)
sketchbot_executable(NAME sketch-sim SOURCES sketch_sim.cpp sketch_sim_faults.cpp DEPS sketchbot::hal_backends
                     sketchbot_toolsupport)
sketchbot_executable(NAME sketch-lola-sim SOURCES sketch_lola_sim.cpp
                     DEPS sketchbot::hal_nao_sim sketchbot_toolsupport)
sketchbot_executable(NAME sketch-jitter SOURCES sketch_jitter.cpp
                     DEPS sketchbot::rt sketchbot::hal_backends sketchbot_bringup)
if(SKETCHBOT_WITH_VISION)
  sketchbot_executable(NAME sketch-plan SOURCES sketch_plan.cpp sketch_plan_flags.cpp
                       DEPS sketchbot::vision_plan sketchbot::config sketchbot_toolsupport)
  sketchbot_executable(NAME sketch-render SOURCES sketch_render.cpp
                       DEPS sketchbot::vision_plan sketchbot::config sketchbot::rt
                       sketchbot_toolsupport)
endif()

# The NAOqi module (NAO V4/V5): sketchd inside NAOqi on the real DCM. Only with the NAOqi SDK
# (SKETCHBOT_WITH_NAOQI; docs/nao.md); not built or tested otherwise.
if(SKETCHBOT_WITH_NAOQI)
  add_library(sketchbot_naoqi SHARED naoqi/sketchbot_module.cpp)
  target_link_libraries(sketchbot_naoqi PRIVATE sketchbot_defaults sketchbot_sketchd_cli
                                                sketchbot::hal_nao_naoqi)
endif()

# The bundle: `cmake --install build/<preset> --prefix DIR --strip` (docs/cross.md, "The
# robot bundle"): the programs as built (static in the NAO presets), the set-up files, the
# example plans and the NAO V6 systemd user unit. Component robot: what runs on the robot;
# host: stroke preparation and the report, where they are built.
include(GNUInstallDirs)
install(TARGETS sketchd sketch-calibrate sketch-jitter sketch-kin sketch-sim sketch-lola-sim
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT robot)
if(SKETCHBOT_WITH_VISION)
  install(TARGETS sketch-plan sketch-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          COMPONENT host)
endif()
if(SKETCHBOT_WITH_NAOQI)
  install(TARGETS sketchbot_naoqi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT robot)
endif()
file(GLOB sketchbot_setups ${PROJECT_SOURCE_DIR}/config/*.yaml)
install(FILES ${sketchbot_setups} DESTINATION ${CMAKE_INSTALL_DATADIR}/sketchbot/config
        COMPONENT robot)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/plans/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/sketchbot/plans COMPONENT robot)
install(FILES ${PROJECT_SOURCE_DIR}/toolchain/deploy/sketchd.service
        DESTINATION ${CMAKE_INSTALL_DATADIR}/sketchbot/systemd COMPONENT robot)
