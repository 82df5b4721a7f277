// Bed file round trip and the errors a damaged or foreign file must produce.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <hdf5.h>

#include "solver/base/error.hpp"
#include "solver/io/bed_file.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using lpbf::io::Bed;

namespace {
Bed sample_bed() {
  Bed b;
  b.center_m = {{1e-4, 2e-4, 2e-5}, {3e-4, 1e-4, 1.9e-5}};
  b.orientation = {{1, 0, 0, 0}, {0.5, 0.5, 0.5, 0.5}};
  b.semi_axes_m = {{2e-5, 1.8e-5, 1.7e-5}, {1.9e-5, 1.9e-5, 1.9e-5}};
  b.shape_m = {2.5, 3.0};
  b.id = {7, 9};
  b.domain_size_m = {1e-3, 5e-4};
  b.periodic_sides = true;
  b.density_kg_per_m3 = 4420;
  b.layer_height_m = 5e-5;
  b.packing_fraction = 0.51;
  b.max_overlap_rel = 0.003;
  b.seed = 42;
  b.method = "rain";
  return b;
}

fs::path tmp(const char* name) { return lpbf::test::scratch_path(name); }

std::string error_of(const fs::path& p) {
  try {
    lpbf::io::read_bed(p);
  } catch (const lpbf::Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(BedFile, RoundTripKeepsEveryField) {
  const auto p = tmp("bed_roundtrip.h5");
  const Bed b = sample_bed();
  lpbf::io::write_bed(p, b);
  const Bed r = lpbf::io::read_bed(p);
  EXPECT_EQ(r.center_m, b.center_m);
  EXPECT_EQ(r.orientation, b.orientation);
  EXPECT_EQ(r.semi_axes_m, b.semi_axes_m);
  EXPECT_EQ(r.shape_m, b.shape_m);
  EXPECT_EQ(r.id, b.id);
  EXPECT_EQ(r.domain_size_m, b.domain_size_m);
  EXPECT_EQ(r.periodic_sides, b.periodic_sides);
  EXPECT_EQ(r.density_kg_per_m3, b.density_kg_per_m3);
  EXPECT_EQ(r.layer_height_m, b.layer_height_m);
  EXPECT_EQ(r.packing_fraction, b.packing_fraction);
  EXPECT_EQ(r.max_overlap_rel, b.max_overlap_rel);
  EXPECT_EQ(r.seed, b.seed);
  EXPECT_EQ(r.method, b.method);
  fs::remove(p);
}

TEST(BedFile, EmptyBedRoundTrips) {
  const auto p = tmp("bed_empty.h5");
  Bed b = sample_bed();
  b.center_m.clear();
  b.orientation.clear();
  b.semi_axes_m.clear();
  b.shape_m.clear();
  b.id.clear();
  lpbf::io::write_bed(p, b);
  EXPECT_EQ(lpbf::io::read_bed(p).size(), 0u);
  fs::remove(p);
}

TEST(BedFile, ErrorsNameTheFileAndTheProblem) {
  EXPECT_NE(error_of("/nonexistent/bed.h5").find("not found"), std::string::npos);
  const auto txt = tmp("bed_not_hdf5.h5");
  { std::ofstream(txt) << "hello"; }
  EXPECT_NE(error_of(txt).find("not an HDF5 file"), std::string::npos);
  fs::remove(txt);

  // A file missing a dataset.
  const auto p = tmp("bed_missing.h5");
  lpbf::io::write_bed(p, sample_bed());
  {
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "/grains/shape_m", H5P_DEFAULT);
    H5Fclose(f);
  }
  const auto msg = error_of(p);
  EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("/grains/shape_m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  fs::remove(p);
}

TEST(BedFile, InvalidGrainsAreRejectedOnWrite) {
  Bed b = sample_bed();
  b.orientation[1] = {1, 1, 0, 0};
  try {
    lpbf::io::write_bed(tmp("bed_bad.h5"), b);
    FAIL() << "non-unit quaternion accepted";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("orientation row 1"), std::string::npos) << e.what();
  }
  b = sample_bed();
  b.shape_m[0] = 1.5;
  EXPECT_THROW(lpbf::io::check_bed(b, "x"), lpbf::Error);
  b = sample_bed();
  b.id[1] = b.id[0];
  EXPECT_THROW(lpbf::io::check_bed(b, "x"), lpbf::Error);
}
