# Run with cmake -P (see bench/CMakeLists.txt): checks that simhuman-bench keeps
# Google Benchmark's own output flags working.
#   1. --benchmark_format=json: stdout is one JSON document with a non-empty
#      "benchmarks" array (and no console summary mixed in)
#   2. console display plus --benchmark_out=FILE --benchmark_out_format=json: the
#      file is that JSON, stdout is the console table followed by the summary
# BENCH (the binary) and FILTER (a --benchmark_filter regex matching one fast
# benchmark) and WORK_DIR are passed with -D.
cmake_policy(VERSION 3.25)
foreach(v BENCH FILTER WORK_DIR)
  if(NOT DEFINED ${v} OR "${${v}}" STREQUAL "")
    message(FATAL_ERROR "check_bench_output.cmake: ${v} is not set")
  endif()
endforeach()
set(args "--benchmark_filter=${FILTER}" --benchmark_min_time=0.01)

function(check_json what text)
  string(JSON type ERROR_VARIABLE err TYPE "${text}" benchmarks)
  if(err OR NOT type STREQUAL "ARRAY")
    message(FATAL_ERROR "bench output: ${what} is not JSON with a \"benchmarks\" array "
                        "(${err}${type}):\n${text}")
  endif()
  string(JSON n LENGTH "${text}" benchmarks)
  if(n LESS 1)
    message(FATAL_ERROR "bench output: ${what} has an empty \"benchmarks\" array (filter '${FILTER}'):\n${text}")
  endif()
  string(JSON name GET "${text}" benchmarks 0 name)
  message(STATUS "bench output: ${what}: JSON, ${n} benchmark(s), first ${name}")
endfunction()

execute_process(COMMAND "${BENCH}" ${args} --benchmark_format=json
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench output: ${BENCH} --benchmark_format=json failed (${rc}):\n${err}\n${out}")
endif()
check_json("stdout of --benchmark_format=json" "${out}")

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(out_file "${WORK_DIR}/bench.json")
execute_process(COMMAND "${BENCH}" ${args} --benchmark_out=${out_file} --benchmark_out_format=json
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench output: ${BENCH} --benchmark_out failed (${rc}):\n${err}\n${out}")
endif()
if(NOT EXISTS "${out_file}")
  message(FATAL_ERROR "bench output: --benchmark_out=${out_file} wrote nothing")
endif()
file(READ "${out_file}" json)
check_json("--benchmark_out file" "${json}")
if(NOT out MATCHES "ns per entity")
  message(FATAL_ERROR "bench output: the console display lost the ns-per-entity summary:\n${out}")
endif()
message(STATUS "bench output: console display keeps the summary")
