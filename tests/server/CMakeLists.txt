# grancyld tests: unit tests of the daemon's domain code, and integration tests that start a
# real grancyld on a loopback port and drive it through the generated stubs.

# The libFuzzer targets (fuzz/, GRANCYL_FUZZ=ON, clang) until the top level adds fuzz/ itself.
if(GRANCYL_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${CMAKE_BINARY_DIR}/fuzz-from-tests)
endif()
if(NOT TARGET grancyld)
  return()
endif()

add_executable(test_server_units test_server_units.cpp)
target_link_libraries(test_server_units PRIVATE grancyld_core GTest::gtest_main)
gtest_discover_tests(test_server_units PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

find_package(Protobuf REQUIRED)  # imported targets are per directory

# Stubs for the reflection test (the subset of grpc.reflection.v1alpha that lists services).
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_gen})
set(_refl_out ${_gen}/reflection_list.pb.cc ${_gen}/reflection_list.pb.h
              ${_gen}/reflection_list.grpc.pb.cc ${_gen}/reflection_list.grpc.pb.h)
add_custom_command(
  OUTPUT ${_refl_out}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/proto
    --cpp_out=${_gen} --grpc_out=${_gen}
    --plugin=protoc-gen-grpc=${GRANCYL_GRPC_CPP_PLUGIN}
    ${CMAKE_CURRENT_SOURCE_DIR}/proto/reflection_list.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/reflection_list.proto protobuf::protoc
  VERBATIM)
add_library(test_reflection_proto STATIC ${_refl_out})
target_include_directories(test_reflection_proto SYSTEM PUBLIC ${_gen})
target_link_libraries(test_reflection_proto PUBLIC grancyl_proto)
target_compile_options(test_reflection_proto PRIVATE -w)

add_executable(test_grancyld test_grancyld.cpp daemon_harness.cpp)
target_link_libraries(test_grancyld PRIVATE grancyl_proto test_reflection_proto GTest::gtest_main
  Threads::Threads)
target_compile_definitions(test_grancyld PRIVATE GRANCYLD_PATH="$<TARGET_FILE:grancyld>")
add_dependencies(test_grancyld grancyld)
gtest_discover_tests(test_grancyld PROPERTIES LABELS integration TIMEOUT 300 DISCOVERY_TIMEOUT 60)

# A generic gRPC client in another language: Python's grpcio and protobuf, grancyl's messages
# built from server reflection alone (deploy/install-deps.sh installs both packages).
execute_process(COMMAND /usr/bin/python3 -c "import grpc, google.protobuf"
                RESULT_VARIABLE _py_grpc OUTPUT_QUIET ERROR_QUIET)
if(_py_grpc EQUAL 0)
  add_test(NAME grancyld.generic_python_client
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/generic_client.py
                   $<TARGET_FILE:grancyld> $<TARGET_FILE:protobuf::protoc> ${PROJECT_SOURCE_DIR}/proto)
  set_tests_properties(grancyld.generic_python_client PROPERTIES LABELS integration TIMEOUT 300)
else()
  message(STATUS "grancyld.generic_python_client: skipped (/usr/bin/python3 lacks grpc or "
                 "google.protobuf: apt-get install python3-grpcio python3-protobuf)")
endif()

# Hardening (docs/reliability.md): access control and names, limits, faults, load. Each is its
# own executable so that ctest can run them in parallel and time them separately.
foreach(t security limits faults load)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp)
    add_executable(test_grancyld_${t} test_${t}.cpp daemon_harness.cpp)
    target_link_libraries(test_grancyld_${t} PRIVATE grancyl_proto test_reflection_proto
      GTest::gtest_main Threads::Threads)
    target_compile_definitions(test_grancyld_${t} PRIVATE GRANCYLD_PATH="$<TARGET_FILE:grancyld>")
    add_dependencies(test_grancyld_${t} grancyld)
    if(t STREQUAL "faults")
      target_link_libraries(test_grancyld_${t} PRIVATE grancyl_io)  # reads the files back
      # Writes that fail on demand (LD_PRELOAD into grancyld): a damaged output file.
      add_library(grancyl_test_fail_writes MODULE fail_writes.c)
      target_link_libraries(grancyl_test_fail_writes PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
      add_dependencies(test_grancyld_${t} grancyl_test_fail_writes)
      target_compile_definitions(test_grancyld_${t} PRIVATE
        GRANCYL_FAIL_WRITES_SHIM="$<TARGET_FILE:grancyl_test_fail_writes>")
    endif()
    # The load test measures what streams cost a run's own thread; a test running beside it
    # on the shared cores would be in that figure (it read 20 % once in a parallel ctest, 2 %
    # alone), so it runs alone.
    set(serial FALSE)
    if(t STREQUAL "load")
      set(serial TRUE)
    endif()
    gtest_discover_tests(test_grancyld_${t} PROPERTIES LABELS integration TIMEOUT 300
      RUN_SERIAL ${serial} DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# The bad-input corpus replayed in CI (tests/fuzz/, docs/reliability.md): scene files, damaged
# checkpoints / snapshots / time series and SubmitRun requests through a real daemon.
if(TARGET grancyl_io AND EXISTS ${PROJECT_SOURCE_DIR}/tests/fuzz/test_corpus_replay.cpp)
  find_package(HDF5 REQUIRED COMPONENTS C)
  add_executable(test_fuzz_corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/test_corpus_replay.cpp daemon_harness.cpp)
  target_include_directories(test_fuzz_corpus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_fuzz_corpus PRIVATE grancyl_io grancyl_scene_file grancyl_proto HDF5::HDF5
    GTest::gtest_main Threads::Threads)
  target_compile_definitions(test_fuzz_corpus PRIVATE GRANCYLD_PATH="$<TARGET_FILE:grancyld>"
    GRANCYL_FUZZ_CORPUS="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
  add_dependencies(test_fuzz_corpus grancyld)
  gtest_discover_tests(test_fuzz_corpus PROPERTIES LABELS integration TIMEOUT 300
    DISCOVERY_TIMEOUT 60)
endif()
