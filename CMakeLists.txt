# The compiled core of dubtour: C++17 headers under src/cpp/include (the geometry and the solvers,
# no Python in them) and one nanobind extension module, dubtour._core, that wraps them.
cmake_minimum_required(VERSION 3.18...3.31)
project(dubtour_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DUBTOUR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Where a development build puts the module (default: next to the Python sources).
set(DUBTOUR_OUTPUT_DIR "${CMAKE_CURRENT_SOURCE_DIR}/src/dubtour" CACHE PATH
    "Directory of the module in a development (non-pip) build")

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT SKBUILD)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
endif()
find_package(nanobind CONFIG REQUIRED)
find_package(Threads REQUIRED)

# The AVX2 and AVX-512 copies of the kernels exist on x86-64 only; elsewhere (aarch64, ...)
# the module has the baseline alone, in generic vector code, and the run-time dispatch offers
# only baseline and scalar (DUBTOUR_X86=0 in the sources). OFF on x86-64 builds that
# configuration there too (to test it).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|x64)$")
  set(DUBTOUR_IS_X86 ON)
else()
  set(DUBTOUR_IS_X86 OFF)
endif()
option(DUBTOUR_X86_LEVELS "Build the AVX2 and AVX-512 kernels (x86-64 only)" ${DUBTOUR_IS_X86})
if(DUBTOUR_X86_LEVELS AND NOT DUBTOUR_IS_X86)
  message(WARNING "DUBTOUR_X86_LEVELS needs x86-64 (CMAKE_SYSTEM_PROCESSOR is "
                  "${CMAKE_SYSTEM_PROCESSOR}): building the baseline only")
  set(DUBTOUR_X86_LEVELS OFF)
endif()
message(STATUS "dubtour: ${CMAKE_SYSTEM_PROCESSOR}, AVX2/AVX-512 kernels: ${DUBTOUR_X86_LEVELS}")

set(DUBTOUR_SOURCES
  src/cpp/python/module.cpp
  src/cpp/python/kernel_bindings.cpp
  src/cpp/python/tour_bindings.cpp
  src/cpp/python/chain_bindings.cpp
  src/cpp/python/interval_bindings.cpp
  src/cpp/python/held_karp_bindings.cpp
  src/cpp/python/gdip_bindings.cpp
  src/cpp/python/min_plus_bindings.cpp
  src/cpp/python/cell_recursion_bindings.cpp
  src/cpp/tour_solver.cpp
  src/cpp/tour_margin.cpp
  src/cpp/simd/kernel_batch.cpp
  src/cpp/simd/kernel_batch_baseline.cpp
)
if(DUBTOUR_X86_LEVELS)
  list(APPEND DUBTOUR_SOURCES
    src/cpp/simd/kernel_batch_avx2.cpp
    src/cpp/simd/kernel_batch_avx512.cpp
    src/cpp/simd/tour_tables_avx2.cpp
    src/cpp/simd/tour_tables_avx512.cpp
  )
endif()
# NOMINSIZE: nanobind otherwise compiles with -Os, which halves the kernel's speed (coordinator)
nanobind_add_module(_core NB_STATIC NOMINSIZE ${DUBTOUR_SOURCES})
# The block kernel once per instruction set; which one runs is decided at run time
# (dubtour/simd/batch.hpp). Everything else is built for the x86-64 baseline: never
# -march=native, so a wheel runs on any x86-64 CPU. (The touring search in tour_solver.cpp has
# an AVX2 copy too, by a target attribute, chosen at run time by the same level.)
# (-Wno-psabi: the kernel's 64-byte vector values are passed between functions of internal
# linkage only, so the note that their calling convention differs without AVX-512 is moot.)
set_source_files_properties(src/cpp/simd/kernel_batch_baseline.cpp PROPERTIES
                            COMPILE_OPTIONS "-Wno-psabi")
if(DUBTOUR_X86_LEVELS)
  target_compile_definitions(_core PRIVATE DUBTOUR_X86=1)
  set_source_files_properties(src/cpp/simd/kernel_batch_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mfma;-Wno-psabi")
  set_source_files_properties(src/cpp/simd/kernel_batch_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-mfma")
  # pair_words over lanes for the touring solver's grid: no FMA outside the polynomials (the
  # same existence tests and margins as the scalar kernel; dubtour/simd/tables.hpp)
  set_source_files_properties(src/cpp/simd/tour_tables_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mno-fma")
  set_source_files_properties(src/cpp/simd/tour_tables_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl")
else()
  target_compile_definitions(_core PRIVATE DUBTOUR_X86=0)
endif()
target_include_directories(_core PRIVATE src/cpp/include)
target_link_libraries(_core PRIVATE Threads::Threads)
# IEEE arithmetic everywhere: no fused multiply-adds, so that every build of the kernel (and
# every instruction set it is compiled for) rounds the same way.
target_compile_options(_core PRIVATE -Wall -Wextra -ffp-contract=off -fno-math-errno)
if(DUBTOUR_SANITIZE)
  target_compile_options(_core PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(_core PRIVATE -fsanitize=address,undefined)
endif()

if(SKBUILD)
  install(TARGETS _core LIBRARY DESTINATION dubtour)
else()
  # A development build (cmake -S . -B build/dev -G Ninja && cmake --build build/dev) puts the
  # module next to the Python sources, for PYTHONPATH=src.
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${DUBTOUR_OUTPUT_DIR}")
endif()
