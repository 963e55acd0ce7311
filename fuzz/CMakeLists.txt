# libFuzzer targets for grancyl's untrusted-input boundaries (docs/reliability.md): the scene
# parser, the checkpoint, H5MD snapshot and time-series readers, and grancyld's SubmitRun
# scene conversion. Clang only, off by default; build them in a tree of their own so that the
# code under test is instrumented too:
#
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DGRANCYL_FUZZ=ON -DGRANCYL_BUILD_BENCH=OFF \
#     -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#     -DCMAKE_C_FLAGS="-fsanitize=address,undefined,fuzzer-no-link" \
#     -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link"
#   cmake --build build-fuzz --target fuzz_scene_file fuzz_checkpoint fuzz_h5md fuzz_timeseries fuzz_submit_request
#   fuzz/run.sh build-fuzz 60      # each target for 60 s on the seed corpora
#
# The CI replay of tests/fuzz/corpus (test_fuzz_corpus) is an ordinary GoogleTest and needs
# none of this.
option(GRANCYL_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(NOT GRANCYL_FUZZ)
  return()
endif()
# Added from the top level or through tests/server (whichever comes first).
get_property(_grancyl_fuzz_added GLOBAL PROPERTY GRANCYL_FUZZ_ADDED)
if(_grancyl_fuzz_added)
  return()
endif()
set_property(GLOBAL PROPERTY GRANCYL_FUZZ_ADDED TRUE)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GRANCYL_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
endif()

set(_fuzz_dir ${CMAKE_CURRENT_LIST_DIR})
function(grancyl_fuzz_target name)
  add_executable(${name} ${_fuzz_dir}/${name}.cpp ${_fuzz_dir}/fuzz_util.cpp)
  target_include_directories(${name} PRIVATE ${_fuzz_dir})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
endfunction()

grancyl_fuzz_target(fuzz_scene_file grancyl_scene_file)
if(TARGET grancyl_io)
  find_package(HDF5 REQUIRED COMPONENTS C)
  grancyl_fuzz_target(fuzz_checkpoint grancyl_io HDF5::HDF5)
  grancyl_fuzz_target(fuzz_h5md grancyl_io HDF5::HDF5)
  grancyl_fuzz_target(fuzz_timeseries grancyl_io HDF5::HDF5)
endif()
if(TARGET grancyld_core)
  grancyl_fuzz_target(fuzz_submit_request grancyld_core)
endif()
