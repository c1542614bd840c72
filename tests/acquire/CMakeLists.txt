dome_add_test_suite(dome_acquire_tests
  SOURCES
    capture_run_test.cpp
    correction_test.cpp
    dome_description_test.cpp
    gphoto2_camera_test.cpp
    half_exr_test.cpp
    ingest_test.cpp
    jpeg_decode_test.cpp
    manifest_test.cpp
    tool_test.cpp
    virtual_dome_test.cpp
  LIBS dome_acquire PkgConfig::TURBOJPEG PkgConfig::OIIO OpenEXR::OpenEXR)
# The correction tests read the AVX-512 kernel's counters (acquire/src/undistort_avx512.h).
target_include_directories(dome_acquire_tests PRIVATE ${PROJECT_SOURCE_DIR}/acquire/src)
# The Directory Browse driver of the installed libgphoto2 (Debian's libgphoto2-6).
execute_process(COMMAND pkg-config --variable=driverdir libgphoto2 OUTPUT_VARIABLE GPHOTO2_CAMLIBS OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND pkg-config --variable=driverdir libgphoto2_port OUTPUT_VARIABLE GPHOTO2_IOLIBS OUTPUT_STRIP_TRAILING_WHITESPACE)
target_compile_definitions(dome_acquire_tests PRIVATE
  DOME_GPHOTO2_CAMLIBS="${GPHOTO2_CAMLIBS}" DOME_GPHOTO2_IOLIBS="${GPHOTO2_IOLIBS}")
# The tool tests run dome-acquire itself (and kill it).
add_dependencies(dome_acquire_tests dome-acquire)
target_compile_definitions(dome_acquire_tests PRIVATE DOME_ACQUIRE_TOOL="$<TARGET_FILE:dome-acquire>")
