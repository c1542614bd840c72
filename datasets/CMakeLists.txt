# dome_datasets: what every stage shares (capture format, cameras, dome
# layouts, image and mesh I/O, progress, random numbers).
add_library(dome_datasets
  src/atomic_file.cpp
  src/camera.cpp
  src/capture.cpp
  src/dome_layout.cpp
  src/image.cpp
  src/json_file.cpp
  src/json_keys.cpp
  src/mesh.cpp
  src/mesh_check.cpp
  src/off_reader.cpp
  src/ply_reader.cpp
  src/progress.cpp
  src/ray_caster.cpp
  src/shapes.cpp
  src/noise.cpp
  src/mesostructure.cpp
  src/ground_truth_objects.cpp
)
target_include_directories(dome_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dome_datasets
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE PkgConfig::OIIO assimp::assimp embree)
