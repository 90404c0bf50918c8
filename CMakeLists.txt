cmake_minimum_required(VERSION 3.25)
project(grasp_server VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Debian 12's packages only; nothing is downloaded.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)  # --db postgresql://...
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs dnn videoio)
find_package(nlohmann_json 3 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(pugixml REQUIRED)  # Label Studio label configs
# libjpeg-turbo, which OpenCV decodes JPEG with: decoding it ourselves counts its warnings.
find_package(JPEG REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256; cpp-httplib links libcrypto too

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

# The whole suite under AddressSanitizer and UndefinedBehaviorSanitizer, in its own build dir.
# `make test` configures build-asan with both options and clang, so one sanitized build holds the
# suite and the libFuzzer targets in fuzz/ (whose short runs are tests there).
option(GRASP_SANITIZE "Build everything with -fsanitize=address,undefined" OFF)
option(GRASP_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
if(GRASP_SANITIZE OR GRASP_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRASP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRASP_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(server/core)
add_subdirectory(server/vision)
add_subdirectory(server/lexicon)
add_subdirectory(storage)
add_subdirectory(api)
add_subdirectory(server)

# Benchmarks only where Debian's libbenchmark-dev is installed, and never sanitized (they would
# time the sanitizers).
find_package(benchmark QUIET)
if(benchmark_FOUND AND NOT (GRASP_SANITIZE OR GRASP_FUZZ))
  add_subdirectory(bench)
endif()

include(CTest)
if(GRASP_FUZZ)
  add_subdirectory(fuzz)
endif()
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
