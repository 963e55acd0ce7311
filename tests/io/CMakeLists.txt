# I/O tests: checkpoints, H5MD snapshots, time series, analysis (engine/io).
find_package(HDF5 REQUIRED COMPONENTS C)  # the surgery helpers damage files with the raw C API

foreach(t test_checkpoint test_h5md test_timeseries test_analyze test_damaged_files test_salvage)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE grancyl_io HDF5::HDF5 GTest::gtest_main)
    gtest_discover_tests(${t} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# A second process reading a time series while a test writes it (SWMR).
add_executable(io_timeseries_probe timeseries_probe.cpp)
target_link_libraries(io_timeseries_probe PRIVATE grancyl_io)
if(TARGET test_timeseries)
  add_dependencies(test_timeseries io_timeseries_probe)
  target_compile_definitions(test_timeseries PRIVATE
    GRANCYL_TIMESERIES_PROBE="$<TARGET_FILE:io_timeseries_probe>")
endif()

# Files checked from Python with h5py, MDAnalysis and the XDMF library (skipped, exit 77,
# when a module is missing).
add_executable(io_make_samples make_samples.cpp)
target_link_libraries(io_make_samples PRIVATE grancyl_io)
add_test(NAME io_python_readers
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_files.py
          $<TARGET_FILE:io_make_samples> ${CMAKE_CURRENT_BINARY_DIR}/python-readers)
set_tests_properties(io_python_readers PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)

# The XDMF sidecar read by the XDMF library itself (Debian libxdmf-dev), when installed.
find_path(GRANCYL_XDMF_INCLUDE XdmfReader.hpp)
find_library(GRANCYL_XDMF_LIB Xdmf PATHS /usr/lib/x86_64-linux-gnu/xdmf/serial NO_DEFAULT_PATH)
find_library(GRANCYL_XDMF_CORE_LIB XdmfCore PATHS /usr/lib/x86_64-linux-gnu/xdmf/serial
             NO_DEFAULT_PATH)
find_package(LibXml2 QUIET)
if(GRANCYL_XDMF_INCLUDE AND GRANCYL_XDMF_LIB AND GRANCYL_XDMF_CORE_LIB AND LibXml2_FOUND)
  add_executable(io_xdmf_check xdmf_check.cpp)
  target_include_directories(io_xdmf_check SYSTEM PRIVATE ${GRANCYL_XDMF_INCLUDE})
  target_compile_options(io_xdmf_check PRIVATE -w)  # the library's headers are noisy
  target_link_libraries(io_xdmf_check PRIVATE ${GRANCYL_XDMF_LIB} ${GRANCYL_XDMF_CORE_LIB}
                        LibXml2::LibXml2 HDF5::HDF5)
  add_test(NAME io_xdmf_reader
    COMMAND sh -c "\"$1\" \"$2\" >/dev/null && \"$3\" \"$2/snap.h5md.xmf\" 50 4" xdmf
            $<TARGET_FILE:io_make_samples> ${CMAKE_CURRENT_BINARY_DIR}/xdmf-reader
            $<TARGET_FILE:io_xdmf_check>)
  set_tests_properties(io_xdmf_reader PROPERTIES LABELS unit TIMEOUT 120)
else()
  message(STATUS "XDMF library not found (libxdmf-dev): the sidecar check is not built")
endif()
