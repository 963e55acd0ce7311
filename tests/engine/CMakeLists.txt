# Engine unit and physics tests (lead). Helpers append self-contained blocks below.
foreach(t test_contact_law test_observables test_simulation test_reference_kernel test_bounces
    test_neighbour_list test_wall_grains
    test_scene_warnings test_pair_kernel)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE grancyl_engine GTest::gtest_main)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
    gtest_discover_tests(${t} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endforeach()
# No allocation in the step loop: an executable of its own, as it replaces operator new.
# OMP_WAIT_POLICY=PASSIVE: two OpenMP threads spinning at every barrier while another test
# holds the other core take minutes for seconds' work (scripts/test.sh sets it for all tests).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_step_allocations.cpp)
  add_executable(test_step_allocations test_step_allocations.cpp)
  target_link_libraries(test_step_allocations PRIVATE grancyl_engine GTest::gtest_main)
  gtest_discover_tests(test_step_allocations PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60
                       ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()

# Scene files (TOML): parsing, validation, round trip and the example scenes.
if(TARGET grancyl_scene_file)
  add_executable(test_scene_file test_scene_file.cpp)
  target_link_libraries(test_scene_file PRIVATE grancyl_scene_file GTest::gtest_main)
  target_compile_definitions(test_scene_file PRIVATE
    GRANCYL_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  gtest_discover_tests(test_scene_file PROPERTIES LABELS unit)
endif()

# Run driver: plan, pause/resume bitwise, cancel (needs the HDF5 outputs).
if(TARGET grancyl_run)
  add_executable(test_run_driver test_run_driver.cpp)
  target_link_libraries(test_run_driver PRIVATE grancyl_run GTest::gtest_main)
  gtest_discover_tests(test_run_driver PROPERTIES LABELS unit)
  # The output-size estimate against a run's files, whose datasets it sums with HDF5's C API.
  find_package(HDF5 REQUIRED COMPONENTS C)
  add_executable(test_output_sizes test_output_sizes.cpp)
  target_link_libraries(test_output_sizes PRIVATE grancyl_run HDF5::HDF5 GTest::gtest_main)
  gtest_discover_tests(test_output_sizes PROPERTIES LABELS unit)
endif()
