find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)
# Debian's kdl_parser.pc requires a missing pluginlib.pc: find the library directly.
find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)

file(GLOB MOTOPT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(motopt_tests ${MOTOPT_TEST_SOURCES})
target_link_libraries(motopt_tests PRIVATE motopt_lib GTest::gtest_main ${orocos_kdl_LIBRARIES} ${KDL_PARSER_LIBRARY} yaml-cpp)
target_include_directories(motopt_tests PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(motopt_tests PRIVATE MOTOPT_BINARY="$<TARGET_FILE:motopt>")
add_dependencies(motopt_tests motopt)
include(GoogleTest)
gtest_discover_tests(motopt_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

file(GLOB MOTOPT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(MOTOPT_BENCH_SOURCES)
  add_executable(motopt_bench ${MOTOPT_BENCH_SOURCES})
  target_link_libraries(motopt_bench PRIVATE motopt_lib benchmark::benchmark)
endif()

# The analysis scripts' math (Morris, Sobol indices, tornado) against closed forms, with Debian's python3.
add_test(NAME analysis.test_gsa COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/analysis/test_gsa.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# The plotting scripts on a small database solved by the real binary (energy, degrees, iterations, failure reasons).
add_test(NAME analysis.test_plots COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/analysis/test_plots.py --motopt $<TARGET_FILE:motopt>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(analysis.test_plots PROPERTIES TIMEOUT 600)

# The page of `motopt view` in headless Chromium (Debian's chromium, driven by playwright-core from
# src/viewer/web): offline, no console errors, the robot drawn and its free foot moving.
add_test(NAME viewer.check_page COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer/run_check_page.sh $<TARGET_FILE:motopt>
         ${CMAKE_CURRENT_BINARY_DIR}/viewer_check_page)
set_tests_properties(viewer.check_page PROPERTIES TIMEOUT 300)
