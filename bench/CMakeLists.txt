# Every *_bench.cpp is one Google Benchmark program linked with every module library.
file(GLOB DSRL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source IN LISTS DSRL_BENCH_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE benchmark::benchmark_main)
  # Benchmarks on the example task files (docs/examples) read them from the source tree.
  target_compile_definitions(${name} PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(module IN LISTS DSRL_MODULES)
    if(TARGET dsrl_${module})
      target_link_libraries(${name} PRIVATE dsrl_${module})
    endif()
  endforeach()
endforeach()
