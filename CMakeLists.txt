cmake_minimum_required(VERSION 3.20)
project(fdpi VERSION 0.1.0 LANGUAGES C CXX)

# ---- options ---------------------------------------------------------------
option(FDPI_NATIVE   "Compile for the building machine's CPU (-march=native)" ON)
option(FDPI_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FDPI_TESTS    "Build the doctest tests" ON)
option(FDPI_BENCH    "Build the Google Benchmark programs" ON)
set(FDPI_BOX2D_SRC "${CMAKE_SOURCE_DIR}/.deps/box2d" CACHE PATH
    "Box2D source tree (Debian's source package, unpacked by `make deps`)")

if(FDPI_TESTS)
  enable_testing()
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE OFF)

# No -ffast-math anywhere: results must be bit-identical for a seed.
# (-Wno-maybe-uninitialized: GCC 12 reports Eigen's AVX intrinsics spuriously)
# -fno-math-errno changes no value (nothing reads errno; sqrt is correctly rounded either
# way) but lets loops with std::sqrt vectorise: without it GCC keeps a branch to the
# errno-setting call in each iteration (Adam's step ran one element at a time)
add_compile_options(-Wall -Wextra -Wno-maybe-uninitialized -ffp-contract=off -fno-math-errno)
if(FDPI_NATIVE)
  add_compile_options(-march=native)
endif()
if(FDPI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# OpenMP through the compiler flag (not OpenMP::OpenMP_CXX, which names libgomp.so and
# so breaks the static link)
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Boost.Math (header-only, Debian's libboost-math-dev): Student's t for the regression gate
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS headers)

# ---- Box2D, static, from Debian's source package ----------------------------
if(NOT EXISTS "${FDPI_BOX2D_SRC}/src/CMakeLists.txt")
  message(FATAL_ERROR "Box2D source not found at ${FDPI_BOX2D_SRC}: run `make deps` first")
endif()
set(BUILD_SHARED_LIBS OFF)
add_subdirectory("${FDPI_BOX2D_SRC}/src" box2d EXCLUDE_FROM_ALL)
# Box2D's own sources: no warnings from code that is not ours
target_compile_options(box2d PRIVATE -w)

# ---- libccd, static, from Debian's source package (libode.a calls its MPR routines) --
set(FDPI_CCD_SRC "${CMAKE_SOURCE_DIR}/.deps/libccd" CACHE PATH
    "libccd source tree (Debian's source package, unpacked by `make deps`)")
if(NOT EXISTS "${FDPI_CCD_SRC}/src/mpr.c")
  message(FATAL_ERROR "libccd source not found at ${FDPI_CCD_SRC}: run `make deps` first")
endif()
file(WRITE "${CMAKE_BINARY_DIR}/ccd_config/ccd/config.h"
     "#ifndef __CCD_CONFIG_H__\n#define __CCD_CONFIG_H__\n#define CCD_DOUBLE\n#endif\n")
add_library(fdpi_ccd STATIC ${FDPI_CCD_SRC}/src/ccd.c ${FDPI_CCD_SRC}/src/mpr.c
            ${FDPI_CCD_SRC}/src/polytope.c ${FDPI_CCD_SRC}/src/support.c ${FDPI_CCD_SRC}/src/vec3.c)
target_include_directories(fdpi_ccd PRIVATE "${CMAKE_BINARY_DIR}/ccd_config" "${FDPI_CCD_SRC}/src")
target_compile_definitions(fdpi_ccd PRIVATE CCD_STATIC_DEFINE)
target_compile_options(fdpi_ccd PRIVATE -w)
# ODE: Debian's static libode.a (double precision)
find_library(FDPI_ODE_LIB NAMES libode.a ode REQUIRED)
find_path(FDPI_ODE_INCLUDE ode/ode.h REQUIRED)

# ---- the simulator library (sim/) -------------------------------------------
file(GLOB_RECURSE FDPI_SIM_SOURCES CONFIGURE_DEPENDS sim/*.cpp)
add_library(fdpi_sim STATIC ${FDPI_SIM_SOURCES})
target_include_directories(fdpi_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(fdpi_sim PUBLIC ${OpenMP_CXX_FLAGS})
target_link_options(fdpi_sim PUBLIC ${OpenMP_CXX_FLAGS})
target_compile_definitions(fdpi_sim PUBLIC dDOUBLE)
target_include_directories(fdpi_sim PUBLIC ${FDPI_ODE_INCLUDE})
target_link_libraries(fdpi_sim PUBLIC box2d ${FDPI_ODE_LIB} fdpi_ccd Eigen3::Eigen)

# ---- the learning library (rl/) ------------------------------------------------------
file(GLOB_RECURSE FDPI_RL_SOURCES CONFIGURE_DEPENDS rl/*.cpp)
add_library(fdpi_rl STATIC ${FDPI_RL_SOURCES})
target_include_directories(fdpi_rl PUBLIC ${CMAKE_SOURCE_DIR})
# zlib (Debian's static libz.a): the checkpoints' CRC-32
find_library(FDPI_Z_LIB NAMES libz.a z REQUIRED)
# libxsmm (Debian's static libxsmm.a): the networks' GEMM kernels (rl/nn/gemm.cpp);
# libxsmmnoblas.a stands in for the BLAS it would otherwise call on shapes it cannot JIT
find_library(FDPI_XSMM_LIB NAMES libxsmm.a REQUIRED)
find_library(FDPI_XSMM_NOBLAS_LIB NAMES libxsmmnoblas.a REQUIRED)
target_link_libraries(fdpi_rl PUBLIC fdpi_sim Eigen3::Eigen ${FDPI_Z_LIB} ${FDPI_XSMM_LIB} ${FDPI_XSMM_NOBLAS_LIB} pthread rt dl m)
# GEMM packing buffers up to 1 MiB on the stack (Eigen's default limit, 128 KiB, sends the
# 2×256 shapes to malloc on every product); one value for every translation unit
target_compile_definitions(fdpi_rl PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=1048576)

# ---- the suite (suite/): the fdpi binary, statically linked ------------------
file(GLOB_RECURSE FDPI_SUITE_LIB_SOURCES CONFIGURE_DEPENDS suite/*.cpp)
list(FILTER FDPI_SUITE_LIB_SOURCES EXCLUDE REGEX "suite/main\\.cpp$")
add_library(fdpi_suite STATIC ${FDPI_SUITE_LIB_SOURCES})
target_include_directories(fdpi_suite PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(fdpi_suite PUBLIC FDPI_VERSION="${PROJECT_VERSION}" FDPI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# SQLite (Debian's static libsqlite3.a): the campaigns' results store
find_library(FDPI_SQLITE_LIB NAMES libsqlite3.a sqlite3 REQUIRED)
target_link_libraries(fdpi_suite PUBLIC fdpi_sim fdpi_rl ${FDPI_SQLITE_LIB} Boost::headers dl m)
# the commit the binary comes from, regenerated at every build (scripts/commit.cmake)
add_custom_target(fdpi_commit ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/fdpi_commit.hpp
          -P ${CMAKE_SOURCE_DIR}/scripts/commit.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/fdpi_commit.hpp)
add_dependencies(fdpi_suite fdpi_commit)
target_include_directories(fdpi_suite PRIVATE ${CMAKE_BINARY_DIR}/generated)

add_executable(fdpi suite/main.cpp)
target_link_libraries(fdpi PRIVATE fdpi_suite)
if(NOT FDPI_SANITIZE)
  target_link_options(fdpi PRIVATE -static)
endif()

# ---- the Python module (python/): fdpi_envs over the same sim/ sources --------------
# A shared module needs position-independent code, which the static fdpi binary does not use:
# the simulator and Box2D are compiled a second time, from the same sources, with PIC.
option(FDPI_PYTHON "Build the Python module fdpi_envs (pybind11 and NumPy from Debian)" ON)
if(FDPI_PYTHON AND NOT FDPI_SANITIZE)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's, beside python3-numpy and python3-pytest
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "the Python module needs python3-dev and pybind11-dev: run `make deps`, "
                        "or configure with -DFDPI_PYTHON=OFF")
  endif()
  file(GLOB_RECURSE FDPI_BOX2D_SOURCES ${FDPI_BOX2D_SRC}/src/*.cpp)
  add_library(fdpi_box2d_pic STATIC ${FDPI_BOX2D_SOURCES})
  target_include_directories(fdpi_box2d_pic PUBLIC ${FDPI_BOX2D_SRC}/include PRIVATE ${FDPI_BOX2D_SRC}/src)
  set_target_properties(fdpi_box2d_pic PROPERTIES CXX_STANDARD 11 POSITION_INDEPENDENT_CODE ON)
  target_compile_options(fdpi_box2d_pic PRIVATE -w)
  # Debian's libode.a is not position-independent: the module links Debian's libode.so (the same
  # build of ODE, which brings its libccd.so); the bit-identity test checks it steps as fdpi does
  find_library(FDPI_ODE_SHARED NAMES libode.so REQUIRED)
  add_library(fdpi_sim_pic STATIC ${FDPI_SIM_SOURCES})
  set_target_properties(fdpi_sim_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(fdpi_sim_pic PUBLIC ${CMAKE_SOURCE_DIR} ${FDPI_ODE_INCLUDE})
  target_compile_options(fdpi_sim_pic PUBLIC ${OpenMP_CXX_FLAGS})
  target_link_options(fdpi_sim_pic PUBLIC ${OpenMP_CXX_FLAGS})
  target_compile_definitions(fdpi_sim_pic PUBLIC dDOUBLE)
  target_link_libraries(fdpi_sim_pic PUBLIC fdpi_box2d_pic ${FDPI_ODE_SHARED} Eigen3::Eigen)
  pybind11_add_module(_fdpi_envs MODULE NO_EXTRAS python/module.cpp)
  target_link_libraries(_fdpi_envs PRIVATE fdpi_sim_pic)
  target_link_options(_fdpi_envs PRIVATE -Wl,--exclude-libs,ALL)
  set_target_properties(_fdpi_envs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/fdpi_envs)
  configure_file(python/fdpi_envs/__init__.py ${CMAKE_BINARY_DIR}/python/fdpi_envs/__init__.py COPYONLY)
  add_custom_target(python DEPENDS _fdpi_envs)
  if(FDPI_TESTS)
    # the C++ side of the bit-identity test: the VecEnv fdpi links (not the module's PIC copy)
    add_executable(fdpi_vecenv_dump python/tests/vecenv_dump.cpp)
    target_link_libraries(fdpi_vecenv_dump PRIVATE fdpi_sim)
    add_dependencies(python fdpi_vecenv_dump)
    file(GLOB FDPI_PY_TESTS CONFIGURE_DEPENDS python/tests/test_*.py)
    foreach(t ${FDPI_PY_TESTS})
      get_filename_component(name ${t} NAME_WE)
      string(REGEX REPLACE "^test_" "" name ${name})
      add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
      set_tests_properties(python.${name} PROPERTIES ENVIRONMENT
        "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FDPI_VECENV_DUMP=$<TARGET_FILE:fdpi_vecenv_dump>;FDPI=$<TARGET_FILE:fdpi>")
    endforeach()
  endif()
endif()

# ---- tests (doctest, through ctest) -----------------------------------------
if(FDPI_TESTS)
  find_path(DOCTEST_INCLUDE doctest/doctest.h REQUIRED)
  file(GLOB_RECURSE FDPI_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(fdpi_tests ${FDPI_TEST_SOURCES})
  target_include_directories(fdpi_tests PRIVATE ${DOCTEST_INCLUDE})
  target_link_libraries(fdpi_tests PRIVATE fdpi_suite)
  # one ctest entry per test file, so failures point at the area
  foreach(src ${FDPI_TEST_SOURCES})
    if(src MATCHES "tests/main\\.cpp$")
      continue()
    endif()
    file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/tests ${src})
    string(REGEX REPLACE "\\.cpp$" "" name ${rel})
    string(REPLACE "/" "." name ${name})
    add_test(NAME ${name} COMMAND fdpi_tests --source-file=*${rel})
  endforeach()
  add_test(NAME cli COMMAND ${CMAKE_SOURCE_DIR}/tests/cli.sh $<TARGET_FILE:fdpi>)
  # the durability test in four parts, side by side (most of their time is spent in fsync);
  # COST: ctest starts them first, so that the longest one does not run alone at the end
  foreach(part sac-fdpi ppo-lag fcsrl other)
    add_test(NAME cli.resume.${part} COMMAND ${CMAKE_SOURCE_DIR}/tests/resume.sh $<TARGET_FILE:fdpi> "" ${part})
    set_tests_properties(cli.resume.${part} PROPERTIES COST 1000)
  endforeach()
  add_test(NAME cli.suite COMMAND ${CMAKE_SOURCE_DIR}/tests/suite.sh $<TARGET_FILE:fdpi>)
  add_test(NAME regress.power COMMAND ${CMAKE_SOURCE_DIR}/tests/regress_power.sh $<TARGET_FILE:fdpi>)
  # the counting-allocator test replaces operator new: its own binary
  if(NOT FDPI_SANITIZE)
    add_executable(fdpi_alloc_tests tests_alloc/update_alloc_test.cpp)
    target_include_directories(fdpi_alloc_tests PRIVATE ${DOCTEST_INCLUDE})
    target_link_libraries(fdpi_alloc_tests PRIVATE fdpi_rl)
    add_test(NAME rl.update_alloc COMMAND fdpi_alloc_tests)
  endif()
endif()

# ---- benchmarks (Google Benchmark) --------------------------------------------
if(FDPI_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench_env bench/bench_env.cpp)
  target_link_libraries(bench_env PRIVATE fdpi_sim benchmark::benchmark)
  add_executable(bench_update bench/bench_update.cpp)
  target_link_libraries(bench_update PRIVATE fdpi_suite benchmark::benchmark)
  add_executable(bench_checkpoint bench/bench_checkpoint.cpp)
  target_link_libraries(bench_checkpoint PRIVATE fdpi_rl fdpi_sim benchmark::benchmark)
  if(FDPI_TESTS)
    add_test(NAME cli.bench_trial COMMAND ${CMAKE_SOURCE_DIR}/tests/bench_trial.sh $<TARGET_FILE:fdpi>
             $<TARGET_FILE:bench_update>)
  endif()
endif()

# ---- calibration tool against the original MuJoCo models (optional) ---------
# loco_compare links Debian's libmujoco (`make compare` installs libmujoco-dev); it is not
# part of the fdpi binary and is skipped when MuJoCo is absent.
find_library(FDPI_MUJOCO_LIB mujoco)
find_path(FDPI_MUJOCO_INCLUDE mujoco/mujoco.h)
if(FDPI_MUJOCO_LIB AND FDPI_MUJOCO_INCLUDE)
  add_executable(loco_compare tools/loco_compare.cpp)
  target_include_directories(loco_compare PRIVATE ${FDPI_MUJOCO_INCLUDE})
  target_link_libraries(loco_compare PRIVATE fdpi_sim ${FDPI_MUJOCO_LIB})
endif()
