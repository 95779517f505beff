# Built by tests/install_test.sh against an installed dustdome (cmake --install).
cmake_minimum_required(VERSION 3.25)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(dustdome REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dustdome::core dustdome::timeline dustdome::fisheye)
