# Fails when a C/C++ source under the project's code directories differs from what
# clang-format makes of it with the root .clang-format (the style the brief asks for).
# Run by ctest as `style.clang_format`: cmake -DCLANG_FORMAT=... -DSOURCE_DIR=... -P this.
set(dirs apps bench client engine fuzz plot render server tests)
set(files "")
foreach(d ${dirs})
  file(GLOB_RECURSE found "${SOURCE_DIR}/${d}/*.cpp" "${SOURCE_DIR}/${d}/*.hpp"
       "${SOURCE_DIR}/${d}/*.h" "${SOURCE_DIR}/${d}/*.c")
  list(APPEND files ${found})
endforeach()
# Leave out build trees made inside a code directory (matched below SOURCE_DIR only, so that a
# source tree that itself lives under some /build.../ path is still checked).
set(kept "")
foreach(f ${files})
  file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
  if(NOT rel MATCHES "(^|/)build[^/]*/")
    list(APPEND kept "${f}")
  endif()
endforeach()
set(files ${kept})
list(LENGTH files n)
if(n EQUAL 0)
  message(FATAL_ERROR "no C/C++ sources found under ${SOURCE_DIR}")
endif()
execute_process(COMMAND ${CLANG_FORMAT} --dry-run -Werror --style=file ${files}
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  string(REGEX MATCHALL "[^\n]*: error: [^\n]*" lines "${err}")
  list(LENGTH lines nbad)
  string(REPLACE ";" "\n" shown "${lines}")
  message(FATAL_ERROR "${nbad} places differ from .clang-format (fix: clang-format -i <file>):\n"
                      "${shown}")
endif()
message(STATUS "${n} files match .clang-format")
