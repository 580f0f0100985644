find_package(benchmark REQUIRED)
add_executable(mdmp_bench bench-engine.cpp)
target_link_libraries(mdmp_bench PRIVATE mdmp_engine benchmark::benchmark)
