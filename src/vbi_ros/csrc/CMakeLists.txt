# _vbi_batch: the batched publish/take extension of vbi_ros (scripts/build_batch.sh builds it
# into the venv's site-packages; without it vbi_ros.batch falls back to rclpy with a warning).
cmake_minimum_required(VERSION 3.16)
project(vbi_batch C)
# the interpreter's include directory and extension suffix, from scripts/build_batch.sh
set(VBI_PYTHON_INCLUDE "" CACHE PATH "Python.h's directory")
set(VBI_EXT_SUFFIX ".so" CACHE STRING "the interpreter's EXT_SUFFIX")
# the ROS prefix of the ros-jazzy wheels (the venv): headers under include/<package>/. Its
# exported cmake targets carry the wheel builder's system paths (/usr/lib64/libtinyxml2.so),
# so the headers and the three libraries are taken directly.
set(VBI_ROS_PREFIX "" CACHE PATH "the ROS prefix (the venv)")
file(GLOB VBI_ROS_INCLUDES LIST_DIRECTORIES true "${VBI_ROS_PREFIX}/include/*")
foreach(lib rcl rmw rcutils)
  find_library(VBI_LIB_${lib} ${lib} PATHS "${VBI_ROS_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
endforeach()
add_library(_vbi_batch MODULE vbi_batch.c)
set_target_properties(_vbi_batch PROPERTIES PREFIX "" SUFFIX "${VBI_EXT_SUFFIX}" C_VISIBILITY_PRESET hidden)
target_include_directories(_vbi_batch PRIVATE "${VBI_PYTHON_INCLUDE}" ${VBI_ROS_INCLUDES})
target_link_libraries(_vbi_batch PRIVATE "${VBI_LIB_rcl}" "${VBI_LIB_rmw}" "${VBI_LIB_rcutils}")
target_compile_options(_vbi_batch PRIVATE -O2 -Wall -Wextra)
install(TARGETS _vbi_batch LIBRARY DESTINATION "${VBI_BATCH_DESTINATION}")
