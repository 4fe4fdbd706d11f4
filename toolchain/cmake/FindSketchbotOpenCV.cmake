# Finds the OpenCV modules vision/ uses (core, imgproc, objdetect for portraits' faces) and
# defines sketchbot::opencv, and
# imgcodecs as sketchbot::opencv_imgcodecs for the tests that write pictures (the product decodes
# with libpng and libjpeg-turbo: Debian's imgcodecs pulls in GDAL and about 120 libraries).
# Debian ships OpenCVConfig.cmake only in the umbrella libopencv-dev, which pulls in about a
# hundred packages (VTK, Qt, ...); the per-module -dev packages we install carry the headers and
# libraries but no CMake config, so look for those directly when the config package is absent.
find_package(OpenCV 4 QUIET CONFIG COMPONENTS core imgproc objdetect imgcodecs)
if(OpenCV_FOUND)
  add_library(sketchbot_opencv INTERFACE)
  target_link_libraries(sketchbot_opencv INTERFACE opencv_core opencv_imgproc opencv_objdetect)
  add_library(sketchbot_opencv_imgcodecs INTERFACE)
  target_link_libraries(sketchbot_opencv_imgcodecs INTERFACE opencv_imgcodecs)
  set(SketchbotOpenCV_FOUND TRUE)
else()
  find_path(SketchbotOpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
  find_library(SketchbotOpenCV_core opencv_core)
  find_library(SketchbotOpenCV_imgproc opencv_imgproc)
  find_library(SketchbotOpenCV_objdetect opencv_objdetect)
  find_library(SketchbotOpenCV_imgcodecs opencv_imgcodecs)
  include(FindPackageHandleStandardArgs)
  find_package_handle_standard_args(
    SketchbotOpenCV REQUIRED_VARS SketchbotOpenCV_INCLUDE_DIR SketchbotOpenCV_core
                                  SketchbotOpenCV_imgproc SketchbotOpenCV_objdetect
                                  SketchbotOpenCV_imgcodecs)
  if(SketchbotOpenCV_FOUND)
    add_library(sketchbot_opencv INTERFACE)
    target_include_directories(sketchbot_opencv SYSTEM INTERFACE ${SketchbotOpenCV_INCLUDE_DIR})
    target_link_libraries(sketchbot_opencv INTERFACE ${SketchbotOpenCV_objdetect}
                                                     ${SketchbotOpenCV_imgproc}
                                                     ${SketchbotOpenCV_core})
    add_library(sketchbot_opencv_imgcodecs INTERFACE)
    target_link_libraries(sketchbot_opencv_imgcodecs INTERFACE sketchbot_opencv
                                                               ${SketchbotOpenCV_imgcodecs})
  endif()
endif()
if(TARGET sketchbot_opencv AND NOT TARGET sketchbot::opencv)
  add_library(sketchbot::opencv ALIAS sketchbot_opencv)
  add_library(sketchbot::opencv_imgcodecs ALIAS sketchbot_opencv_imgcodecs)
endif()
