# dome_acquire: drive a camera dome (libgphoto2 or the virtual dome), the
# journalled capture run, ingest of image folders, low-level correction.
add_library(dome_acquire
  src/capture_run.cpp
  src/colour_fit.cpp
  src/correction.cpp
  src/dome_description.cpp
  src/gphoto2_camera.cpp
  src/half_exr.cpp
  src/image_check.cpp
  src/ingest.cpp
  src/jpeg_decode.cpp
  src/manifest.cpp
  src/sha256.cpp
  src/undistort_avx2.cpp
  src/undistort_avx512.cpp
  src/virtual_dome.cpp
)
target_include_directories(dome_acquire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
# TurboJPEG (libjpeg-turbo) decodes the cameras' JPEGs for the correction.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET GLOBAL libturbojpeg)
target_link_libraries(dome_acquire
  PUBLIC dome_datasets Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::GPHOTO2 PkgConfig::OIIO PkgConfig::TURBOJPEG)

dome_add_stage_tool(acquire tool/acquire_tool.cpp)
