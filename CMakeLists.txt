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
add_library(sqfilm_core STATIC
  cpp/src/surfaces.cpp
  cpp/src/mesh.cpp
  cpp/src/functionals.cpp
  cpp/src/contact.cpp
  cpp/src/film.cpp
  cpp/src/initial_mesh.cpp
  cpp/src/upkeep.cpp
  cpp/src/solver/newton.cpp
  cpp/src/solver/predictor.cpp
  cpp/src/solver/continuation.cpp
  cpp/src/solver/minimizer.cpp
  cpp/src/quality.cpp
)
target_include_directories(sqfilm_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(sqfilm_core PUBLIC Eigen3::Eigen CGAL::CGAL)
target_compile_options(sqfilm_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_compile_definitions(sqfilm_core PUBLIC CGAL_DISABLE_ROUNDING_MATH_CHECK)

option(SQFILM_BUILD_PYTHON "Build the pybind11 module" ON)
option(SQFILM_BUILD_BENCH "Build the C++ benchmark executables" ON)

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
endif()

if(SQFILM_BUILD_BENCH)
  foreach(b bench_kernels bench_equilibrium)
    add_executable(${b} bench/${b}.cpp)
    target_link_libraries(${b} PRIVATE sqfilm_core)
    if(SKBUILD)
      install(TARGETS ${b} DESTINATION sqfilm/bin)
    endif()
  endforeach()
endif()
