# Google Benchmark kernels: bench/bench_<name>.cpp -> build/bench/bench_<name>.
# Whole-case throughput scripts live beside them (bench/*.sh, run via scripts/bench).
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lpbf_solver benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE LPBF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
