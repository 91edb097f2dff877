// Benchmark driver: Google Benchmark's usual console output, followed by a summary
// in the unit the targets are stated in — nanoseconds per entity (CPU time divided
// by the benchmark's argument) — and each figure as a ratio to the plain-array
// floor measured in the same run.
//
// The summary is console text, so it is added only when the display format is the
// console (the default). With --benchmark_format=json or =csv (or BENCHMARK_FORMAT in
// the environment) Google Benchmark's own reporter writes stdout untouched, and
// --benchmark_out=FILE / --benchmark_out_format work either way (the file reporter is
// always Google Benchmark's own).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace {

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  explicit SummaryReporter(OutputOptions options) : ConsoleReporter(options) {}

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
    std::printf("\nns per entity (CPU time / argument)%s\n",
                floor > 0 ? ", and for iteration the ratio to BM_PlainArrays_PosVel" : "");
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

// The display options Google Benchmark itself would use, read the way it reads them:
// the environment (BENCHMARK_FORMAT, BENCHMARK_COLOR, BENCHMARK_COUNTERS_TABULAR)
// first, then --flag=value arguments, the last one winning. Its flag values are not
// public API, so they are read here from the same sources before Initialize().
struct DisplayFlags {
  std::string format = "console";
  std::string color = "auto";
  bool tabular = false;
};

bool truthy(std::string_view v) {
  return v.empty() || v == "1" || v == "t" || v == "T" || v == "y" || v == "Y" || v == "true" || v == "TRUE" ||
         v == "True" || v == "yes" || v == "YES" || v == "Yes";
}

DisplayFlags read_display_flags(int argc, char** argv) {
  DisplayFlags f;
  if (const char* e = std::getenv("BENCHMARK_FORMAT")) f.format = e;
  if (const char* e = std::getenv("BENCHMARK_COLOR")) f.color = e;
  if (const char* e = std::getenv("BENCHMARK_COUNTERS_TABULAR")) f.tabular = truthy(e);
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](std::string_view flag, std::string_view& out) {
      if (a.substr(0, flag.size()) != flag) return false;
      if (a.size() == flag.size()) {  // bare boolean flag
        out = {};
        return true;
      }
      if (a[flag.size()] != '=') return false;
      out = a.substr(flag.size() + 1);
      return true;
    };
    std::string_view v;
    if (value("--benchmark_format", v))
      f.format = std::string(v);
    else if (value("--benchmark_color", v))
      f.color = v.empty() ? "true" : std::string(v);
    else if (value("--benchmark_counters_tabular", v))
      f.tabular = truthy(v);
  }
  return f;
}

benchmark::ConsoleReporter::OutputOptions console_options(const DisplayFlags& f) {
  bool color = false;
  if (f.color == "auto") {
    const char* term = std::getenv("TERM");
    color = isatty(STDOUT_FILENO) && term != nullptr && std::strcmp(term, "dumb") != 0 && *term != '\0';
  } else {
    color = truthy(f.color) || f.color == "force";
  }
  int o = benchmark::ConsoleReporter::OO_None;
  if (color) o |= benchmark::ConsoleReporter::OO_Color;
  if (f.tabular) o |= benchmark::ConsoleReporter::OO_Tabular;
  return static_cast<benchmark::ConsoleReporter::OutputOptions>(o);
}

}  // namespace

int main(int argc, char** argv) {
  const DisplayFlags flags = read_display_flags(argc, argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  if (flags.format == "console") {
    SummaryReporter reporter(console_options(flags));
    benchmark::RunSpecifiedBenchmarks(&reporter);
  } else {
    // json, csv (or a bad value, which Google Benchmark reports itself).
    benchmark::RunSpecifiedBenchmarks();
  }
  benchmark::Shutdown();
  return 0;
}
