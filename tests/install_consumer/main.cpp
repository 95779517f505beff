// A program outside the tree that links the installed libraries through find_package(dustdome).
#include <dustdome/fisheye/domemaster.h>
#include <dustdome/optics/extinction.h>

#include <cstdio>

int main() {
    const auto k = dustdome::optics::channelExtinctionRatios(3.1);
    std::printf("A_B/A_V %.3f, face size for 4K %d\n", k.b,
                dustdome::fisheye::fullResolutionFaceSize({.size = 4096}));
}
