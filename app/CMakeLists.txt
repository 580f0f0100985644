add_executable(mdmp main.cpp)
target_link_libraries(mdmp PRIVATE mdmp_engine)
