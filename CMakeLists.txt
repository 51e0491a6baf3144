cmake_minimum_required(VERSION 3.25)
project(hexsort VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE ccache)
if(CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE})
endif()

option(HEXSORT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(HEXSORT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(HEXSORT_SANITIZE)
endif()

find_package(CGAL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
find_package(Threads REQUIRED)
find_library(TETGEN_LIBRARY NAMES tet REQUIRED)
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)

set(HEXSORT_WARNINGS -Wall -Wextra -Wpedantic)

# The library: one flat folder, a file pair per stage.
file(GLOB HEXSORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(hexsort_lib STATIC ${HEXSORT_SOURCES})
target_include_directories(hexsort_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_include_directories(hexsort_lib SYSTEM PRIVATE ${TETGEN_INCLUDE_DIR})
target_compile_options(hexsort_lib PRIVATE ${HEXSORT_WARNINGS})
target_compile_definitions(hexsort_lib PRIVATE TETLIBRARY)
target_link_libraries(hexsort_lib PUBLIC nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE CGAL::CGAL Eigen3::Eigen ${TETGEN_LIBRARY})

# The command-line tool lands at build/hexsort.
file(GLOB HEXSORT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/*.cpp)
add_executable(hexsort ${HEXSORT_APP_SOURCES})
target_compile_options(hexsort PRIVATE ${HEXSORT_WARNINGS})
target_link_libraries(hexsort PRIVATE hexsort_lib CLI11::CLI11)

# Tests: one GoogleTest binary, every TEST registered with CTest.
enable_testing()
file(GLOB HEXSORT_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(hexsort_tests ${HEXSORT_TESTS})
target_compile_options(hexsort_tests PRIVATE ${HEXSORT_WARNINGS})
target_link_libraries(hexsort_tests PRIVATE hexsort_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(hexsort_tests PRIVATE
  HEXSORT_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
  HEXSORT_BINARY="$<TARGET_FILE:hexsort>")
add_dependencies(hexsort_tests hexsort)
include(GoogleTest)
gtest_discover_tests(hexsort_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Benchmark: a small timed driver over the pipeline stages.
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/bench.cpp)
  add_executable(hexsort_bench ${CMAKE_SOURCE_DIR}/bench/bench.cpp)
  target_compile_options(hexsort_bench PRIVATE ${HEXSORT_WARNINGS})
  target_link_libraries(hexsort_bench PRIVATE hexsort_lib)
endif()

# Fuzz targets (make fuzz): one libFuzzer binary per surface reader, built with
# clang and -fsanitize=fuzzer,address,undefined over the reader and validation
# sources only. Configure a separate tree with -DHEXSORT_FUZZ=ON and clang++.
option(HEXSORT_FUZZ "Build the libFuzzer targets of the surface readers (clang only)" OFF)
if(HEXSORT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HEXSORT_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(HEXSORT_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_library(hexsort_fuzz_lib STATIC ${CMAKE_SOURCE_DIR}/src/io_read.cpp ${CMAKE_SOURCE_DIR}/src/surface.cpp
                                      ${CMAKE_SOURCE_DIR}/src/surface_cgal.cpp ${CMAKE_SOURCE_DIR}/src/weld.cpp)
  target_include_directories(hexsort_fuzz_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(hexsort_fuzz_lib PRIVATE ${HEXSORT_WARNINGS} ${HEXSORT_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
  target_link_libraries(hexsort_fuzz_lib PRIVATE CGAL::CGAL)
  add_custom_target(fuzz_targets)
  foreach(format stl obj off ply)
    add_executable(fuzz_${format} ${CMAKE_SOURCE_DIR}/fuzz/fuzz_reader.cpp)
    target_compile_definitions(fuzz_${format} PRIVATE HEXSORT_FUZZ_FORMAT=".${format}")
    target_compile_options(fuzz_${format} PRIVATE ${HEXSORT_WARNINGS} ${HEXSORT_FUZZ_FLAGS} -fsanitize=fuzzer)
    target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${format} PRIVATE hexsort_fuzz_lib)
    add_dependencies(fuzz_targets fuzz_${format})
  endforeach()
endif()
