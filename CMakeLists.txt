cmake_minimum_required(VERSION 3.25)
project(loopbench VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Install layout (`cmake --install build --prefix P`): P/bin/loopbench and its data in
# P/share/loopbench/ (bench/CMakeLists.txt).
include(GNUInstallDirs)

# LB_SANITIZE=ON: AddressSanitizer + UndefinedBehaviorSanitizer on every target (compile and
# link), for `bench/quickstart sanitize` in its own build folder. Any UB report aborts the test.
option(LB_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(LB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(Catch2 2.13 REQUIRED)
find_package(CLI11 REQUIRED)

# Include paths are rooted at the repository: #include "models/model_spec.h".
set(LB_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

enable_testing()
include(CTest)
include(Catch)

# One Catch2 main shared by every test executable.
add_library(lb_catch_main OBJECT tests/catch_main.cc)
target_link_libraries(lb_catch_main PUBLIC Catch2::Catch2)

# lb_add_test(<name> SOURCES a.cc b.cc LIBS lib1 lib2)
# Builds one Catch2 executable and registers each of its test cases with CTest.
function(lb_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} $<TARGET_OBJECTS:lb_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${LB_ROOT})
  target_compile_definitions(${name} PRIVATE LB_SOURCE_DIR="${LB_ROOT}"
                                             LB_BINARY_DIR="${CMAKE_BINARY_DIR}")
  # `-w NoTests`: a registered name that selects no test case fails instead of passing
  # silently (CMake cuts a discovered name at a ';', so such a case would never run).
  catch_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                       EXTRA_ARGS -w NoTests
                       PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(bench/core)
add_subdirectory(bench/report)
add_subdirectory(models)
add_subdirectory(controllers)
add_subdirectory(renders)
add_subdirectory(bench)
add_subdirectory(tests)
