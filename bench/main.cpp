// Benchmark driver: Google Benchmark's usual console output, followed by a summary
// in the unit the targets are stated in — nanoseconds per entity (CPU time divided
// by the benchmark's argument) — and each figure as a ratio to the plain-array
// floor measured in the same run.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      double n = 0;
      try {
        n = std::stod(r.run_name.args);
      } catch (...) {
        continue;
      }
      if (n <= 0) continue;
      const double ns = r.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(r.time_unit) * 1e9;
      if (!figures_.count(r.benchmark_name())) order_.push_back(r.benchmark_name());
      figures_[r.benchmark_name()] = ns / n;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    if (order_.empty()) return;
    double floor = 0;
    for (const auto& [name, v] : figures_)
      if (name.rfind("BM_PlainArrays_PosVel/", 0) == 0) floor = v;
    std::printf("\nns per entity (CPU time / argument)%s\n", floor > 0 ? ", and for iteration the ratio to BM_PlainArrays_PosVel" : "");
    for (const std::string& name : order_) {
      const double v = figures_[name];
      const bool iteration = name.find("Iterate") != std::string::npos || name.find("PlainArrays") != std::string::npos;
      if (floor > 0 && iteration)
        std::printf("  %-48s %10.3f ns   %6.2fx\n", name.c_str(), v, v / floor);
      else
        std::printf("  %-48s %10.3f ns\n", name.c_str(), v);
    }
  }

 private:
  std::map<std::string, double> figures_;
  std::vector<std::string> order_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
