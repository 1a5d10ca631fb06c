# libFuzzer targets; need clang (configure with CMAKE_CXX_COMPILER=clang++ and
# -DDSRL_BUILD_FUZZERS=ON). scripts/fuzz.sh builds the same target without CMake.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "DSRL_BUILD_FUZZERS needs clang; skipping fuzz/ (use scripts/fuzz.sh)")
  return()
endif()
add_executable(formula_fuzz formula_fuzz.cpp)
target_compile_options(formula_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(formula_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(formula_fuzz PRIVATE dsrl_spec)
