#pragma once
// The sections of the campaign report, each one HTML <section> with a fixed id (kSectionIds):
// a section whose data the database does not hold says so in one line instead of vanishing.
#include <array>
#include <string>
#include <vector>

#include "campaign/store/sqlite.hpp"
#include "campaign/store/report_reader.hpp"

namespace lpbf::report {

inline constexpr std::array<const char*, 7> kSectionIds = {"summary",     "process-window", "cross-validation", "calibration",
                                                           "accuracy",    "failures",       "fields"};

struct Provenance {
  std::string db_path, generator, written_utc;
};

std::string summary_section(const campaign::ReportReader& reader, const Provenance& provenance);
// P-v map per campaign with the regime of each case, the regime boundary, measured points of
// the calibrations; maps of the mean and sd of every surrogate over power and speed.
std::string window_section(const campaign::ReportReader& reader);
std::string cross_validation_section(const campaign::ReportReader& reader);
std::string calibration_section(const campaign::ReportReader& reader);
std::string accuracy_section(campaign::Db& db, const campaign::ReportReader& reader);
std::string failures_section(const campaign::ReportReader& reader);
std::string fields_section(const campaign::ReportReader& reader);

// Measured process points of the calibrations (from their result's residual rows, mapped to
// laser.power_W and laser.speed_m_per_s by the calibration's own inputs).
struct MeasuredPoint {
  double power_W = 0, speed_m_per_s = 0;
  std::string label;
};
std::vector<MeasuredPoint> measured_points(const std::vector<campaign::ReportCalibration>& calibrations);

}  // namespace lpbf::report
