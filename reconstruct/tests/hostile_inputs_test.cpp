// FITS inputs whose headers lie (issue 18): a header claiming 100000 x 100000 pixels over no data
// allocated 80 GB and failed with an unnamed std::bad_alloc; now it is refused from its header,
// naming the file, before any pixel buffer exists.
#include "dustdome/reconstruct/inputs.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/testing/error_of.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <string>

namespace dustdome::reconstruct {
namespace {

// A primary header as the FITS standard (4.0, section 4.1) lays it out: 80-character cards,
// "END", padded with spaces to a 2880-byte block; then `dataBytes` bytes of zeros.
std::string fitsFile(long width, long height, int bitpix, std::size_t dataBytes) {
    auto card = [](const std::string& key, const std::string& value) {
        std::string c = key;
        c.resize(8, ' ');
        c += "= " + std::string(20 - value.size(), ' ') + value;
        c.resize(80, ' ');
        return c;
    };
    std::string h = card("SIMPLE", "T") + card("BITPIX", std::to_string(bitpix)) +
                    card("NAXIS", "2") + card("NAXIS1", std::to_string(width)) +
                    card("NAXIS2", std::to_string(height));
    std::string end = "END";
    end.resize(80, ' ');
    h += end;
    h.resize(2880, ' ');
    return h + std::string(dataBytes, '\0');
}

TEST(HostileFits, AHeaderClaimingMorePixelsThanTheFileHoldsIsRefused) {
    const dustdome::testing::Scratch scratch("reconstruct", "hostile-fits");
    const std::filesystem::path huge = scratch.dir / "huge.fits";
    writeFileAtomically(huge, fitsFile(100000, 100000, -32, 2880));
    EXPECT_EQ(dustdome::testing::errorOf([&] { readSkyImage(huge); }),
              huge.string() +
                  ": error: the FITS header claims 100000x100000 pixels of -32 bits (37.3 GiB), "
                  "but the file has 2880 bytes of data after its header");
    // The same header over the data it claims, at a size that fits: read, not refused.
    const std::filesystem::path small = scratch.dir / "small.fits";
    std::string bytes = fitsFile(4, 3, 8, 2880);
    bytes[2880 + 5] = 7;  // one bright pixel: an image, not an empty one
    writeFileAtomically(small, bytes);
    const SkyImage img = readSkyImage(small);
    EXPECT_EQ(img.width, 4);
    EXPECT_EQ(img.height, 3);
    EXPECT_EQ(img.values[std::size_t(1) * 4 + 1], 7.0);  // FITS row 2 of 3 is our row 1
}

TEST(HostileFits, AFifoIsRefusedNotWaitedOn) {
    // cfitsio's open blocked until something wrote to the FIFO.
    const dustdome::testing::Scratch scratch("reconstruct", "fifo-fits");
    const std::filesystem::path fifo = scratch.dir / "sky.fits";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_EQ(dustdome::testing::errorOf([&] { readSkyImage(fifo); }),
              fifo.string() + ": error: not a regular file");
}

}  // namespace
}  // namespace dustdome::reconstruct
