cmake_minimum_required(VERSION 3.25)
project(dsrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Off by default: the binary then runs on any x86-64, and the network kernels still use AVX2 or
# AVX-512 where the CPU has them (chosen at run time, src/nn/cpu.cpp). ON builds everything for the
# build machine's CPU only (a binary that may die with SIGILL on an older node).
option(DSRL_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
option(DSRL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DSRL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(DSRL_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

# The Python module (python/, docs/PYTHON.md) is built where pybind11 and Python's headers are
# found; on Debian it is built for the system Python, /usr/bin/python3, whatever else is on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the dsrl module is built for")
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND)
  option(DSRL_BUILD_PYTHON "Build the Python module (python/)" ON)
else()
  option(DSRL_BUILD_PYTHON "Build the Python module (python/)" OFF)
endif()

# Every dependency is a Debian package; nothing is downloaded at configure or build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(muparser REQUIRED)
find_package(Threads REQUIRED)

# dsrl_warnings: how the project's own code is compiled (never passed on to users of the library).
# dsrl_abi: what every translation unit that sees dsrl's headers must agree on (passed on).
add_library(dsrl_warnings INTERFACE)
# -Wno-maybe-uninitialized: GCC 12 reports false positives inside Eigen's AVX kernels.
target_compile_options(dsrl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
add_library(dsrl_abi INTERFACE)
if(DSRL_NATIVE)
  target_compile_options(dsrl_abi INTERFACE -march=native)
endif()
target_compile_definitions(dsrl_abi INTERFACE EIGEN_MPL2_ONLY)
add_library(dsrl_options INTERFACE)
target_link_libraries(dsrl_options INTERFACE dsrl_warnings dsrl_abi)
set_target_properties(dsrl_abi PROPERTIES EXPORT_NAME abi)
set_target_properties(dsrl_warnings PROPERTIES EXPORT_NAME warnings)

include(GNUInstallDirs)

# dsrl_module(NAME SOURCES ... DEPS ...): one library target per module, dsrl_NAME, also known as
# dsrl::NAME. The build holds the layering: a module's code sees its own public headers and those
# of the modules it links (through a per-module include directory that holds only
# dsrl/NAME -> include/dsrl/NAME), never the rest of include/ or src/.
function(dsrl_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(dsrl_${name} STATIC ${M_SOURCES})
  add_library(dsrl::${name} ALIAS dsrl_${name})
  set(staging ${PROJECT_BINARY_DIR}/module_include/${name})
  file(MAKE_DIRECTORY ${staging}/dsrl)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/dsrl/${name} ${staging}/dsrl/${name} SYMBOLIC)
  target_include_directories(dsrl_${name}
    PUBLIC $<BUILD_INTERFACE:${staging}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src/${name})
  target_link_libraries(dsrl_${name} PUBLIC dsrl_abi ${M_DEPS} PRIVATE dsrl_warnings)
  set_target_properties(dsrl_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS dsrl_${name} EXPORT dsrlTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/dsrl/${name}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dsrl)
endfunction()

# dsrl_test(NAME SOURCES ... DEPS ...): a GoogleTest executable registered with CTest.
function(dsrl_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${PROJECT_SOURCE_DIR}/tests/support/scratch.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE DSRL_TEST_SUPPORT_DIR="${PROJECT_SOURCE_DIR}/tests/support")
  target_link_libraries(${name} PRIVATE ${T_DEPS} dsrl_warnings GTest::gtest GTest::gmock
                        GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "DSRL_BINARY=${PROJECT_BINARY_DIR}/dsrl")
endfunction()

if(DSRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(DSRL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Modules in dependency order (docs/ARCHITECTURE.md); each folder adds itself only once it exists.
set(DSRL_MODULES core plant task spec reward env nn agent controller eval shield run verify experiment)
foreach(module IN LISTS DSRL_MODULES)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

add_subdirectory(apps/dsrl)
if(DSRL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# An installed dsrl is a CMake package: find_package(dsrl) and link dsrl::env, dsrl::run, ...
include(CMakePackageConfigHelpers)
install(TARGETS dsrl_abi dsrl_warnings EXPORT dsrlTargets)
install(EXPORT dsrlTargets NAMESPACE dsrl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsrl)
configure_package_config_file(cmake/dsrlConfig.cmake.in ${PROJECT_BINARY_DIR}/dsrlConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsrl)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dsrlConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dsrlConfig.cmake ${PROJECT_BINARY_DIR}/dsrlConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dsrl)
install(TARGETS dsrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(DSRL_BUILD_TESTS)
  # DSRL_SKIP_TEST_MODULES: a list of modules whose tests are not built (for a quick local build).
  foreach(module IN LISTS DSRL_MODULES)
    if(EXISTS ${PROJECT_SOURCE_DIR}/tests/${module}/CMakeLists.txt AND NOT module IN_LIST DSRL_SKIP_TEST_MODULES)
      add_subdirectory(tests/${module})
    endif()
  endforeach()
  add_subdirectory(tests/cli)
  add_test(NAME InstalledPackage.ConsumerBuildsWithFindPackage
           COMMAND ${PROJECT_SOURCE_DIR}/tests/consumer/check.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(InstalledPackage.ConsumerBuildsWithFindPackage PROPERTIES
                       PASS_REGULAR_EXPRESSION "steps 15 deadline_safe")
endif()
if(DSRL_BUILD_BENCHMARKS AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(DSRL_BUILD_FUZZERS AND EXISTS ${PROJECT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
