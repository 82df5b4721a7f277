#include "solver/io/bed_file.hpp"

#include <cmath>
#include <unordered_set>

#include <fmt/core.h>
#include <hdf5.h>

#include "solver/base/error.hpp"

namespace lpbf::io {

namespace {

// Owns one HDF5 identifier; closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

// HDF5 prints its own error stack to stderr by default; our messages say what failed.
struct QuietHdf5 {
  QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};

void write_matrix(hid_t file, const std::string& name, const double* data, hsize_t rows, hsize_t cols,
                  const std::string& path) {
  const hsize_t dims[2] = {rows, cols};
  Handle space(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose);
  Handle set(H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (!set.ok() || H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Error(fmt::format("{}: cannot write dataset {}", path, name));
}

void write_ints(hid_t file, const std::string& name, const std::int64_t* data, hsize_t n, const std::string& path) {
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle set(H5Dcreate2(file, name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (!set.ok() || H5Dwrite(set.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Error(fmt::format("{}: cannot write dataset {}", path, name));
}

void write_attr(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* data, hsize_t n,
                const std::string& path) {
  Handle space(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), mem_type, data) < 0)
    throw Error(fmt::format("{}: cannot write attribute {}", path, name));
}

void write_string_attr(hid_t obj, const char* name, const std::string& value, const std::string& path) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (!attr.ok() || H5Awrite(attr.get(), type.get(), padded.data()) < 0)
    throw Error(fmt::format("{}: cannot write attribute {}", path, name));
}

// Reads dataset `name` as rows x cols doubles (cols = 0: a 1-D dataset of `rows`).
std::vector<double> read_matrix(hid_t file, const std::string& name, hsize_t rows, hsize_t cols,
                                const std::string& path) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0)
    throw Error(fmt::format("{}: dataset {} is missing", path, name));
  Handle set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Handle space(H5Dget_space(set.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  const int want_rank = cols ? 2 : 1;
  if (rank != want_rank || dims[0] != rows || (cols && dims[1] != cols))
    throw Error(fmt::format("{}: dataset {} has shape {}{}, expected {}{} (grain_count = {})", path, name, dims[0],
                            rank == 2 ? fmt::format(" x {}", dims[1]) : "", rows,
                            cols ? fmt::format(" x {}", cols) : "", rows));
  std::vector<double> out(rows * std::max<hsize_t>(cols, 1));
  if (!out.empty() && H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error(fmt::format("{}: cannot read dataset {} as float64", path, name));
  return out;
}

std::vector<std::int64_t> read_ints(hid_t file, const std::string& name, hsize_t rows, const std::string& path) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0)
    throw Error(fmt::format("{}: dataset {} is missing", path, name));
  Handle set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Handle space(H5Dget_space(set.get()), H5Sclose);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  if (rank != 1 || dims[0] != rows)
    throw Error(fmt::format("{}: dataset {} has {} entries, expected {} (grain_count)", path, name,
                            rank == 1 ? dims[0] : 0, rows));
  std::vector<std::int64_t> out(rows);
  if (rows && H5Dread(set.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error(fmt::format("{}: cannot read dataset {} as integers", path, name));
  return out;
}

Handle open_attr(hid_t obj, const char* name, const std::string& path) {
  if (H5Aexists(obj, name) <= 0) throw Error(fmt::format("{}: attribute {} is missing", path, name));
  return Handle(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
}

void read_attr(hid_t obj, const char* name, hid_t mem_type, void* data, hsize_t n, const std::string& path) {
  Handle attr = open_attr(obj, name, path);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count != static_cast<hssize_t>(n))
    throw Error(fmt::format("{}: attribute {} has {} values, expected {}", path, name, count, n));
  if (H5Aread(attr.get(), mem_type, data) < 0)
    throw Error(fmt::format("{}: cannot read attribute {}", path, name));
}

double read_double_attr(hid_t obj, const char* name, const std::string& path) {
  double v = 0;
  read_attr(obj, name, H5T_NATIVE_DOUBLE, &v, 1, path);
  return v;
}

std::int64_t read_int_attr(hid_t obj, const char* name, const std::string& path) {
  std::int64_t v = 0;
  read_attr(obj, name, H5T_NATIVE_INT64, &v, 1, path);
  return v;
}

std::string read_string_attr(hid_t obj, const char* name, const std::string& path) {
  Handle attr = open_attr(obj, name, path);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) throw Error(fmt::format("{}: attribute {} is not a string", path, name));
  if (H5Tis_variable_str(type.get()) > 0) {
    char* s = nullptr;
    Handle mem(H5Tget_native_type(type.get(), H5T_DIR_DEFAULT), H5Tclose);
    if (H5Aread(attr.get(), mem.get(), &s) < 0 || !s)
      throw Error(fmt::format("{}: cannot read attribute {}", path, name));
    std::string out(s);
    H5free_memory(s);
    return out;
  }
  std::string out(H5Tget_size(type.get()), '\0');
  if (H5Aread(attr.get(), type.get(), out.data()) < 0)
    throw Error(fmt::format("{}: cannot read attribute {}", path, name));
  out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  return out;
}

}  // namespace

void check_bed(const Bed& bed, const std::string& origin) {
  const std::size_t n = bed.size();
  if (bed.orientation.size() != n || bed.semi_axes_m.size() != n || bed.shape_m.size() != n || bed.id.size() != n)
    throw Error(fmt::format("{}: grain arrays disagree in length (center {}, orientation {}, semi_axes {}, "
                            "shape_m {}, id {})",
                            origin, n, bed.orientation.size(), bed.semi_axes_m.size(), bed.shape_m.size(),
                            bed.id.size()));
  for (int k = 0; k < 2; ++k)
    if (!(bed.domain_size_m[k] > 0) || !std::isfinite(bed.domain_size_m[k]))
      throw Error(fmt::format("{}: domain_size_m = [{}, {}], expected two positive lengths", origin,
                              bed.domain_size_m[0], bed.domain_size_m[1]));
  if (!(bed.density_kg_per_m3 > 0)) throw Error(fmt::format("{}: density_kg_per_m3 must be > 0", origin));
  std::unordered_set<std::int64_t> ids;
  for (std::size_t i = 0; i < n; ++i) {
    for (double v : bed.center_m[i])
      if (!std::isfinite(v)) throw Error(fmt::format("{}: /grains/center row {} is not finite", origin, i));
    const auto& q = bed.orientation[i];
    const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(std::abs(qn - 1.0) < 1e-6))
      throw Error(fmt::format("{}: /grains/orientation row {} has norm {}, expected a unit quaternion (w, x, y, z)",
                              origin, i, qn));
    for (double v : bed.semi_axes_m[i])
      if (!(v > 0) || !std::isfinite(v))
        throw Error(fmt::format("{}: /grains/semi_axes row {} = {}, expected positive lengths [m]", origin, i, v));
    if (!(bed.shape_m[i] >= 2.0) || !std::isfinite(bed.shape_m[i]))
      throw Error(fmt::format("{}: /grains/shape_m row {} = {}, expected m >= 2", origin, i, bed.shape_m[i]));
    if (!ids.insert(bed.id[i]).second)
      throw Error(fmt::format("{}: /grains/id row {} repeats id {}", origin, i, bed.id[i]));
  }
}

void write_bed(const std::filesystem::path& path, const Bed& bed) {
  static QuietHdf5 quiet;
  const std::string p = path.string();
  check_bed(bed, p);
  Handle file(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw Error(fmt::format("{}: cannot create the bed file", p));
  const hsize_t n = bed.size();
  {
    Handle g(H5Gcreate2(file.get(), "/grains", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.ok()) throw Error(fmt::format("{}: cannot create group /grains", p));
  }
  // std::array rows are contiguous doubles; an empty bed still gets its (0-row) datasets.
  static const double none[4] = {0, 0, 0, 0};
  static const std::int64_t no_id = 0;
  write_matrix(file.get(), "/grains/center", n ? bed.center_m.front().data() : none, n, 3, p);
  write_matrix(file.get(), "/grains/orientation", n ? bed.orientation.front().data() : none, n, 4, p);
  write_matrix(file.get(), "/grains/semi_axes", n ? bed.semi_axes_m.front().data() : none, n, 3, p);
  write_matrix(file.get(), "/grains/shape_m", n ? bed.shape_m.data() : none, n, 0, p);
  write_ints(file.get(), "/grains/id", n ? bed.id.data() : &no_id, n, p);

  const hid_t f = file.get();
  const std::int64_t version = kBedFormatVersion, count = static_cast<std::int64_t>(n),
                     periodic = bed.periodic_sides ? 1 : 0;
  write_attr(f, "format_version", H5T_STD_I64LE, H5T_NATIVE_INT64, &version, 1, p);
  write_attr(f, "grain_count", H5T_STD_I64LE, H5T_NATIVE_INT64, &count, 1, p);
  write_attr(f, "packing_fraction", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &bed.packing_fraction, 1, p);
  write_attr(f, "layer_height_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &bed.layer_height_m, 1, p);
  write_attr(f, "max_overlap_rel", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &bed.max_overlap_rel, 1, p);
  write_attr(f, "domain_size_m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, bed.domain_size_m.data(), 2, p);
  write_attr(f, "periodic_sides", H5T_STD_I64LE, H5T_NATIVE_INT64, &periodic, 1, p);
  write_attr(f, "density_kg_per_m3", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &bed.density_kg_per_m3, 1, p);
  write_attr(f, "seed", H5T_STD_I64LE, H5T_NATIVE_INT64, &bed.seed, 1, p);
  write_string_attr(f, "method", bed.method, p);
}

Bed read_bed(const std::filesystem::path& path) {
  static QuietHdf5 quiet;
  const std::string p = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error(fmt::format("{}: bed file not found{}", p, ec ? " (" + ec.message() + ")" : std::string{}));
  if (H5Fis_hdf5(p.c_str()) <= 0) throw Error(fmt::format("{}: not an HDF5 file (expected a bed from `lpbf bed`)", p));
  Handle file(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw Error(fmt::format("{}: cannot open the bed file", p));
  const hid_t f = file.get();

  const std::int64_t version = read_int_attr(f, "format_version", p);
  if (version != kBedFormatVersion)
    throw Error(fmt::format("{}: bed format_version {} is not supported (expected {})", p, version, kBedFormatVersion));
  const std::int64_t count = read_int_attr(f, "grain_count", p);
  if (count < 0) throw Error(fmt::format("{}: grain_count = {}, expected >= 0", p, count));
  const auto n = static_cast<hsize_t>(count);

  Bed bed;
  const auto center = read_matrix(f, "/grains/center", n, 3, p);
  const auto orient = read_matrix(f, "/grains/orientation", n, 4, p);
  const auto axes = read_matrix(f, "/grains/semi_axes", n, 3, p);
  bed.shape_m = read_matrix(f, "/grains/shape_m", n, 0, p);
  bed.id = read_ints(f, "/grains/id", n, p);
  bed.center_m.resize(n);
  bed.orientation.resize(n);
  bed.semi_axes_m.resize(n);
  for (hsize_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      bed.center_m[i][k] = center[3 * i + k];
      bed.semi_axes_m[i][k] = axes[3 * i + k];
    }
    for (int k = 0; k < 4; ++k) bed.orientation[i][k] = orient[4 * i + k];
  }
  bed.packing_fraction = read_double_attr(f, "packing_fraction", p);
  bed.layer_height_m = read_double_attr(f, "layer_height_m", p);
  bed.max_overlap_rel = read_double_attr(f, "max_overlap_rel", p);
  read_attr(f, "domain_size_m", H5T_NATIVE_DOUBLE, bed.domain_size_m.data(), 2, p);
  bed.periodic_sides = read_int_attr(f, "periodic_sides", p) != 0;
  bed.density_kg_per_m3 = read_double_attr(f, "density_kg_per_m3", p);
  bed.seed = read_int_attr(f, "seed", p);
  bed.method = read_string_attr(f, "method", p);
  check_bed(bed, p);
  return bed;
}

}  // namespace lpbf::io
