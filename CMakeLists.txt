cmake_minimum_required(VERSION 3.18)
project(sqfilm LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# System libraries only: Debian's Eigen 3.4 and CGAL 5.5 (no downloads at configure time).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)

# The static core: the Python module, the benchmarks and any C++ test link this one library.
# Layers, each using only the ones above it: mesh (connectivity and the data that follows it),
# geometry (the constraint surfaces and the film's functionals), film (the film and its upkeep),
# solver (the constrained minimiser).
add_library(sqfilm_core STATIC
  cpp/src/mesh/halfedge_mesh.cpp
  cpp/src/mesh/mesh_data.cpp
  cpp/src/geometry/surfaces.cpp
  cpp/src/geometry/functionals.cpp
  cpp/src/geometry/contact.cpp
  cpp/src/geometry/fan_breaks.cpp
  cpp/src/geometry/wetted_area.cpp
  cpp/src/geometry/interpolation_error.cpp
  cpp/src/film/sizing.cpp
  cpp/src/film/film.cpp
  cpp/src/film/initial_mesh.cpp
  cpp/src/film/curvature_sizing.cpp
  cpp/src/film/vertex_average.cpp
  cpp/src/film/upkeep.cpp
  cpp/src/film/quality.cpp
  cpp/src/film/neck.cpp
  cpp/src/solver/newton.cpp
  cpp/src/solver/predictor.cpp
  cpp/src/solver/continuation.cpp
  cpp/src/solver/minimizer.cpp
  cpp/src/solver/consistency.cpp
)
target_include_directories(sqfilm_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(sqfilm_core PUBLIC Eigen3::Eigen CGAL::CGAL)
target_compile_options(sqfilm_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_compile_definitions(sqfilm_core PUBLIC CGAL_DISABLE_ROUNDING_MATH_CHECK)

option(SQFILM_BUILD_PYTHON "Build the pybind11 module" ON)
option(SQFILM_BUILD_BENCH "Build the C++ benchmark executables" ON)
# The unit tests need Catch2 (Debian's catch2); the wheel build (scikit-build-core) leaves them out.
if(SKBUILD)
  set(_sqfilm_tests_default OFF)
else()
  set(_sqfilm_tests_default ON)
endif()
option(SQFILM_BUILD_TESTS "Build the C++ unit tests (Catch2), run by ctest" ${_sqfilm_tests_default})

if(SQFILM_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  python_add_library(_core MODULE
    cpp/bindings/module.cpp
    cpp/bindings/bind_geometry.cpp
    cpp/bindings/bind_film.cpp
    WITH_SOABI)
  target_link_libraries(_core PRIVATE sqfilm_core pybind11::headers)
  install(TARGETS _core DESTINATION sqfilm)
  # The documents the package's outputs cite (the report links validation.md) travel with it.
  install(FILES docs/model.md docs/validation.md DESTINATION sqfilm/docs)
endif()

if(SQFILM_BUILD_BENCH)
  foreach(b bench_kernels bench_equilibrium)
    add_executable(${b} bench/${b}.cpp)
    target_link_libraries(${b} PRIVATE sqfilm_core)
  endforeach()
endif()

if(SQFILM_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  enable_testing()
  include(Catch)
  add_executable(sqfilm_tests
    cpp/tests/test_main.cpp
    cpp/tests/test_halfedge_mesh.cpp
    cpp/tests/test_mesh_data.cpp
    cpp/tests/test_film.cpp
    cpp/tests/test_geometry.cpp)
  target_link_libraries(sqfilm_tests PRIVATE sqfilm_core Catch2::Catch2)
  target_compile_options(sqfilm_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
  catch_discover_tests(sqfilm_tests)
endif()
