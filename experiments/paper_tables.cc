#include "experiments/paper_tables.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace crowdrl::experiments {

namespace {
constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
}  // namespace

const std::vector<PaperRow>& PaperTable1() {
  static const auto* rows = new std::vector<PaperRow>{
      {"DS-RNN", 20, kNone, kNone, 70.0, 17.66, 21.81, 11.52, 0.38},
      {"Const vel + HH Attn", 20, kNone, kNone, 79.0, 23.48, 28.70, 3.74, 0.43},
      {"Truth + HH Attn", 20, kNone, kNone, 93.0, 19.68, 25.40, 2.45, 0.44},
      {"GST + HH Attn", 20, kNone, kNone, 93.0, 16.33, 22.31, 4.67, 0.44},
      {"TGRF", 20, kNone, kNone, 95.0, 18.49, 24.25, 4.36, 0.43},
      {"DS-RNN With Ours", 20, kNone, kNone, 71.0, 20.76, 22.71, 9.54, 0.38},
      {"Const vel + HH Attn With Ours", 20, kNone, kNone, 92.0, 16.98, 22.66, 5.82, 0.41},
      {"Truth + HH Attn With Ours", 20, kNone, kNone, 96.0, 19.89, 26.15, 1.99, 0.45},
      {"GST + HH Attn With Ours", 20, kNone, kNone, 97.0, 18.44, 24.38, 2.94, 0.45},
  };
  return *rows;
}

const std::vector<PaperRow>& PaperTable2() {
  static const auto* rows = new std::vector<PaperRow>{
      {"GST + HH Attn", 30, kNone, kNone, 75.0, 18.99, 22.44, 7.26, kNone},
      {"TGRF", 30, kNone, kNone, 73.0, 21.65, 24.69, 7.55, kNone},
      {"Ours", 30, kNone, kNone, 82.0, 20.83, 25.48, 6.74, kNone},
      {"GST + HH Attn", 25, kNone, kNone, 84.0, 17.89, 22.50, 5.54, kNone},
      {"TGRF", 25, kNone, kNone, 86.0, 20.29, 25.29, 5.12, kNone},
      {"Ours", 25, kNone, kNone, 95.0, 19.70, 25.45, 3.51, kNone},
      {"GST + HH Attn", 20, kNone, kNone, 93.0, 16.33, 22.31, 4.67, kNone},
      {"TGRF", 20, kNone, kNone, 95.0, 18.49, 24.25, 4.36, kNone},
      {"Ours", 20, kNone, kNone, 97.0, 18.44, 24.38, 2.94, kNone},
      {"GST + HH Attn", 15, kNone, kNone, 96.0, 14.92, 21.37, 3.26, kNone},
      {"TGRF", 15, kNone, kNone, 97.0, 17.50, 23.75, 3.23, kNone},
      {"Ours", 15, kNone, kNone, 98.0, 16.67, 22.89, 1.98, kNone},
      {"GST + HH Attn", 10, kNone, kNone, 98.0, 13.78, 20.29, 2.13, kNone},
      {"TGRF", 10, kNone, kNone, 98.0, 15.73, 22.24, 1.84, kNone},
      {"Ours", 10, kNone, kNone, 100.0, 15.22, 21.43, 1.11, kNone},
  };
  return *rows;
}

const std::vector<PaperRow>& PaperTable3() {
  static const auto* rows = new std::vector<PaperRow>{
      {"", 20, 2, 0.005, 81, 15.08, 20.36, 6.52, 0.42},
      {"", 20, 2, 0.05, 91, 16.78, 22.56, 5.82, 0.41},
      {"", 20, 2, 0.1, 84, 21.00, 25.62, 5.10, 0.43},
      {"", 20, 2, 0.2, 86, 22.42, 27.46, 3.15, 0.45},
      {"", 20, 6, 0.005, 92, 15.45, 21.54, 6.88, 0.43},
      {"", 20, 6, 0.05, 79, 16.40, 21.10, 8.83, 0.40},
      {"", 20, 6, 0.1, 94, 17.12, 23.25, 5.25, 0.43},
      {"", 20, 6, 0.2, 4, 30.30, 22.21, 10.93, 0.39},
      {"", 20, 8, 0.005, 87, 15.75, 21.16, 8.25, 0.41},
      {"", 20, 8, 0.05, 24, 25.86, 29.62, 9.83, 0.40},
      {"", 20, 8, 0.1, 93, 18.58, 24.83, 3.74, 0.44},
      {"", 20, 8, 0.2, 68, 27.44, 31.00, 4.48, 0.40},
      {"", 20, 10, 0.005, 84, 14.79, 20.72, 8.60, 0.40},
      {"", 20, 10, 0.05, 86, 16.55, 21.74, 9.61, 0.40},
      {"", 20, 10, 0.1, 14, 26.54, 26.88, 8.63, 0.39},
      {"", 20, 10, 0.2, 7, 20.60, 23.60, 11.86, 0.38},
  };
  return *rows;
}

const PaperRow* PaperTable1Row(const char* method) {
  for (const PaperRow& r : PaperTable1()) {
    if (std::strcmp(r.method, method) == 0) return &r;
  }
  return nullptr;
}

}  // namespace crowdrl::experiments
