#pragma once
// Particle snapshots for ParaView: DIR/fields.h5 holds one group per snapshot
// (/snapshot_NNNN, attribute time_s) with positions (N x 3), T_K, liquid_fraction, beta, alpha_ms,
// alpha_wid, alpha_gb, grain_id, velocity_m_per_s (N x 3) and any extra named scalar fields;
// DIR/fields.xdmf is an XDMF 3
// temporal collection of Polyvertex grids referencing those datasets, rewritten after every
// snapshot so an interrupted run is still readable. A field passed as nullptr is not written
// (modules that did not run allocate nothing).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lpbf::io {

struct ExtraField {
  std::string name;      // dataset name: [A-Za-z0-9_]+
  const double* values;  // length n
};

struct SnapshotFields {
  std::size_t n = 0;
  const double* x_m = nullptr;
  const double* y_m = nullptr;
  const double* z_m = nullptr;
  const double* T_K = nullptr;
  const double* liquid_fraction = nullptr;
  const double* beta = nullptr;
  const double* alpha_ms = nullptr;
  const double* alpha_wid = nullptr;
  const double* alpha_gb = nullptr;
  const std::int32_t* grain_id = nullptr;
  // Velocity components [m/s] (melt_flow, moving grains): one N x 3 dataset, an XDMF Vector.
  const double* vx_m_per_s = nullptr;
  const double* vy_m_per_s = nullptr;
  const double* vz_m_per_s = nullptr;
  std::vector<ExtraField> extra{};
};

class SnapshotWriter {
 public:
  // Creates out_dir if needed and truncates out_dir/fields.h5. Throws lpbf::Error naming the path.
  explicit SnapshotWriter(const std::filesystem::path& out_dir);
  ~SnapshotWriter();
  SnapshotWriter(const SnapshotWriter&) = delete;
  SnapshotWriter& operator=(const SnapshotWriter&) = delete;

  // Positions are required; times must increase.
  void write(double t_s, const SnapshotFields& fields);

  std::size_t snapshots() const { return entries_.size(); }
  std::filesystem::path h5_path() const { return dir_ / "fields.h5"; }
  std::filesystem::path xdmf_path() const { return dir_ / "fields.xdmf"; }

 private:
  struct Entry {
    double t_s;
    std::string group;
    std::size_t n;
    std::vector<std::string> scalars;   // datasets besides positions, Float64 unless grain_id
    bool velocity = false;              // velocity_m_per_s (N x 3) written
  };
  void write_xdmf() const;

  std::filesystem::path dir_;
  std::int64_t file_ = -1;   // hid_t
  std::vector<Entry> entries_;
  std::vector<double> xyz_;  // interleaving buffer, reused
};

}  // namespace lpbf::io
