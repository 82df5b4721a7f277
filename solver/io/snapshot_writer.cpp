#include "solver/io/snapshot_writer.hpp"

#include <hdf5.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <system_error>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::io {

namespace {

// Closes an HDF5 handle at scope exit with the right H5*close.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

void check(herr_t status, const std::filesystem::path& file, const std::string& what) {
  if (status < 0) throw Error(fmt::format("{}: HDF5 failed to {} (disk full or file-size limit?)", file.string(), what));
}

void write_dataset(hid_t group, const std::string& name, hid_t mem_type, hid_t file_type, const void* data,
                   std::size_t rows, std::size_t cols, const std::filesystem::path& file) {
  const hsize_t dims[2] = {rows, cols};
  Handle space{H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr), H5Sclose};
  Handle set{H5Dcreate2(group, name.c_str(), file_type, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  if (space.id < 0 || set.id < 0) throw Error(fmt::format("{}: HDF5 failed to create dataset {}", file.string(), name));
  check(H5Dwrite(set.id, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file, "write dataset " + name);
}

bool valid_field_name(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

}  // namespace

SnapshotWriter::SnapshotWriter(const std::filesystem::path& out_dir) : dir_(out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw Error(fmt::format("{}: cannot create output directory: {}", dir_.string(), ec.message()));
  file_ = H5Fcreate(h5_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw Error(fmt::format("{}: cannot create HDF5 file (disk full or not writable?)", h5_path().string()));
  write_xdmf();
}

SnapshotWriter::~SnapshotWriter() {
  if (file_ >= 0) H5Fclose(file_);
}

void SnapshotWriter::write(double t_s, const SnapshotFields& f) {
  const auto h5 = h5_path();
  if (!f.x_m || !f.y_m || !f.z_m) throw Error(fmt::format("{}: snapshot at t = {} s has no positions", h5.string(), t_s));
  if (!std::isfinite(t_s) || (!entries_.empty() && !(t_s > entries_.back().t_s)))
    throw Error(fmt::format("{}: snapshot times must increase, got {} s after {} s", h5.string(), t_s,
                            entries_.empty() ? 0.0 : entries_.back().t_s));
  Entry e{t_s, fmt::format("snapshot_{:04d}", entries_.size()), f.n, {}};
  Handle group{H5Gcreate2(file_, e.group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose};
  if (group.id < 0) throw Error(fmt::format("{}: cannot create group {}", h5.string(), e.group));
  {
    Handle space{H5Screate(H5S_SCALAR), H5Sclose};
    Handle attr{H5Acreate2(group.id, "time_s", H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
    check(attr.id < 0 ? -1 : H5Awrite(attr.id, H5T_NATIVE_DOUBLE, &t_s), h5, "write time_s");
  }
  xyz_.resize(3 * f.n);
  for (std::size_t a = 0; a < f.n; ++a) {
    xyz_[3 * a] = f.x_m[a];
    xyz_[3 * a + 1] = f.y_m[a];
    xyz_[3 * a + 2] = f.z_m[a];
  }
  write_dataset(group.id, "positions", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, xyz_.data(), f.n, 3, h5);
  std::vector<std::pair<std::string, const double*>> scalars = {
      {"T_K", f.T_K},          {"liquid_fraction", f.liquid_fraction}, {"beta", f.beta},
      {"alpha_ms", f.alpha_ms}, {"alpha_wid", f.alpha_wid},             {"alpha_gb", f.alpha_gb}};
  for (const auto& x : f.extra) {
    if (!valid_field_name(x.name) || x.name == "positions" || x.name == "grain_id")
      throw Error(fmt::format("{}: extra field name '{}' must be [A-Za-z0-9_]+ and not a built-in", h5.string(), x.name));
    for (const auto& s : scalars)
      if (s.first == x.name) throw Error(fmt::format("{}: extra field '{}' duplicates a field", h5.string(), x.name));
    scalars.emplace_back(x.name, x.values);
  }
  for (const auto& [name, values] : scalars) {
    if (!values) continue;
    write_dataset(group.id, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, values, f.n, 1, h5);
    e.scalars.push_back(name);
  }
  if (f.grain_id) {
    write_dataset(group.id, "grain_id", H5T_NATIVE_INT32, H5T_STD_I32LE, f.grain_id, f.n, 1, h5);
    e.scalars.push_back("grain_id");
  }
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), h5, "flush");
  entries_.push_back(std::move(e));
  write_xdmf();
}

void SnapshotWriter::write_xdmf() const {
  // Written to a temporary and renamed, so a reader never sees half a file.
  const auto tmp = dir_ / "fields.xdmf.tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error(fmt::format("{}: cannot write", tmp.string()));
    out << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
        << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const Entry& e : entries_) {
      const auto item = [&](const std::string& name, const char* type, int precision, const std::string& dims) {
        return fmt::format(
            "<DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">fields.h5:/{}/{}</DataItem>",
            dims, type, precision, e.group, name);
      };
      out << fmt::format("      <Grid Name=\"{}\" GridType=\"Uniform\">\n", e.group)
          << fmt::format("        <Time Value=\"{:.17g}\"/>\n", e.t_s)
          << fmt::format("        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\"/>\n", e.n)
          << "        <Geometry GeometryType=\"XYZ\">\n"
          << "          " << item("positions", "Float", 8, fmt::format("{} 3", e.n)) << "\n"
          << "        </Geometry>\n";
      for (const auto& s : e.scalars) {
        const bool integer = s == "grain_id";
        out << fmt::format("        <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Node\">\n", s)
            << "          " << item(s, integer ? "Int" : "Float", integer ? 4 : 8, std::to_string(e.n)) << "\n"
            << "        </Attribute>\n";
      }
      out << "      </Grid>\n";
    }
    out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
    out.close();   // the buffered tail fails only here on a full disk
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw Error(fmt::format("{}: write failed (disk full or file-size limit?)", xdmf_path().string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, xdmf_path(), ec);
  if (ec) throw Error(fmt::format("{}: cannot write: {}", xdmf_path().string(), ec.message()));
}

}  // namespace lpbf::io
