# libFuzzer targets of the readers of outside data (README.md here). Built
# with -DDOME_FUZZ=ON and clang; the top-level CMakeLists.txt instruments
# every library with fuzzer-no-link + ASan + UBSan, and only these
# executables get libFuzzer's main. run.sh builds the target `fuzz` alone,
# so the tools and tests of the same configuration are never compiled.
set(DOME_FUZZ_TARGETS ply off rig_json btf_header scene ubo2014 manifest)
set(fuzz_libs_ply dome_datasets)
set(fuzz_libs_off dome_datasets)
set(fuzz_libs_rig_json dome_datasets)
set(fuzz_libs_btf_header dome_btf)
set(fuzz_libs_scene dome_render)
set(fuzz_libs_ubo2014 dome_btf)
set(fuzz_libs_manifest dome_acquire)

add_custom_target(fuzz)
foreach(name ${DOME_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${fuzz_libs_${name}})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz fuzz_${name})
endforeach()

# Writes the generated seeds (fuzz_seeds.cpp says which); not part of `fuzz`.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE dome_btf dome_acquire)
