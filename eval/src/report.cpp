#include "dome/eval/report.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/error.h"
#include "dome/datasets/image.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/ray_caster.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {
namespace {

std::string base64(const std::string& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  for (size_t i = 0; i < data.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(data[i])) << 16;
    if (i + 1 < data.size()) v |= uint32_t(uint8_t(data[i + 1])) << 8;
    if (i + 2 < data.size()) v |= uint32_t(uint8_t(data[i + 2]));
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < data.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < data.size() ? table[v & 63] : '=';
  }
  return out;
}

std::string embed(const fs::path& png, const std::string& caption, int width = 0) {
  if (!fs::exists(png)) return "<p><em>missing: " + png.filename().string() + "</em></p>";
  std::ostringstream s;
  s << "<figure><img src=\"data:image/png;base64," << base64(readFile(png)) << "\"";
  if (width > 0) s << " width=\"" << width << "\"";
  s << "><figcaption>" << caption << "</figcaption></figure>";
  return s.str();
}

const json* stepOutput(const json& metrics, const std::string& name) {
  for (const json& s : metrics["steps"])
    if (s["name"] == name && !s["output"].is_null()) return &s["output"];
  return nullptr;
}

// The fit step's missing entries by reason (btf.h), as shares of all entries.
std::vector<std::pair<std::string, double>> missingShares(const json* fit) {
  std::vector<std::pair<std::string, double>> out;
  if (!fit || !fit->contains("measurement")) return out;
  const json& m = (*fit)["measurement"];
  if (!m.contains("missing_by_reason") || !m.contains("entries") || m["entries"].get<double>() <= 0) return out;
  for (const auto& [reason, count] : m["missing_by_reason"].items())
    out.emplace_back(reason, count.get<double>() / m["entries"].get<double>());
  return out;
}

double value(const json* j, const std::vector<const char*>& path) {
  if (!j) return std::nan("");
  const json* at = j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return std::nan("");
    at = &(*at)[key];
  }
  return at->is_number() ? at->get<double>() : std::nan("");
}

// A grid of capture images (rows: lights, columns: cameras), tone-mapped.
void writeCaptureMosaic(const fs::path& captureFolder, const fs::path& png) {
  Capture capture = readCapture(captureFolder, {false});
  const Rig& rig = capture.rig;
  size_t n = std::min<size_t>(6, rig.cameras.size());
  std::vector<size_t> picks;
  for (size_t k = 0; k < n; ++k) picks.push_back(k * rig.cameras.size() / n);
  const Camera& first = rig.cameras[0];
  Image mosaic(int(n) * first.width, int(n) * first.height);
  for (size_t r = 0; r < n; ++r)
    for (size_t c = 0; c < n; ++c) {
      int camera = rig.cameras[picks[c]].id, light = rig.lights[picks[r]].id;
      if (!capture.hasImage(camera, light)) continue;
      Image image = capture.loadImage(camera, light);
      for (int y = 0; y < image.height && y < first.height; ++y)
        for (int x = 0; x < image.width && x < first.width; ++x)
          for (int k = 0; k < 3; ++k)
            mosaic.at(int(c) * first.width + x, int(r) * first.height + y)[k] = image.at(x, y)[k] * 2.f;
    }
  writePngSrgb(png, mosaic);
}

void writeMaskMosaic(const fs::path& masks, const fs::path& png) {
  std::vector<fs::path> files;
  if (fs::is_directory(masks))
    for (const auto& e : fs::directory_iterator(masks))
      if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) return;
  size_t n = std::min<size_t>(files.size(), 12);
  Image first = readImage(files[0], ImageTransfer::Linear);
  Image mosaic(int(n) * first.width, first.height);
  for (size_t k = 0; k < n; ++k) {
    Image m = readImage(files[k * files.size() / n], ImageTransfer::Linear);
    for (int y = 0; y < m.height && y < first.height; ++y)
      for (int x = 0; x < m.width && x < first.width; ++x)
        for (int c = 0; c < 3; ++c) mosaic.at(int(k) * first.width + x, y)[c] = m.at(x, y)[c];
  }
  writePngSrgb(png, mosaic);
}

// Debian's interpreter, which has python3-matplotlib (another python3 on PATH may not).
std::string python() { return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3"; }

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a plot of eval/scripts; true when it wrote its image.
bool plot(const std::string& script, const std::vector<std::string>& args, const fs::path& png) {
  std::string command = python() + " " + quoted((fs::path(DOME_EVAL_SCRIPTS_DIR) / script).string());
  for (const std::string& a : args) command += " " + quoted(a);
  command += " " + quoted(png.string()) + " 2>/dev/null";
  fs::remove(png);
  return std::system(command.c_str()) == 0 && fs::exists(png);
}

std::string number(double v, int precision = 4) {
  if (!std::isfinite(v)) return "&ndash;";
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace

void printDemoSummary(const json& metrics, FILE* out) {
  const json* geom = stepOutput(metrics, "geometry");
  const json* fit = stepOutput(metrics, "btf-fit");
  const json* complete = stepOutput(metrics, "btf-complete");
  const json* compress = stepOutput(metrics, "btf-compress");
  std::fprintf(out, "%-44s %s\n", "stage / metric", "value");
  std::fprintf(out, "%-44s %.3g mm\n", "hull accuracy (mean, hull -> truth)", 1e3 * value(geom, {"accuracy", "mean"}));
  std::fprintf(out, "%-44s %.3g mm\n", "hull completeness (mean, seen truth)", 1e3 * value(geom, {"completeness", "mean"}));
  std::fprintf(out, "%-44s %.3g mm\n", "hull Hausdorff", 1e3 * value(geom, {"hausdorff"}));
  std::fprintf(out, "%-44s %.3f\n", "hull F-score", value(geom, {"f_score"}));
  std::fprintf(out, "%-44s %.1f %%\n", "BTF entries missing (occlusion, coverage)",
               100 * value(fit, {"measurement", "missing_fraction"}));
  for (const auto& [reason, share] : missingShares(fit))
    std::fprintf(out, "%-44s %.2f %%\n", ("  " + reason).c_str(), 100 * share);
  std::fprintf(out, "%-44s %.4g\n", "completion model RMSE (its training entries)",
               complete && complete->contains("model_rmse") ? value(complete, {"model_rmse"}) : value(complete, {"lpca_rmse"}));
  std::fprintf(out, "%-44s %.4g (ratio %.1f)\n", "LPCA compression RMSE", value(compress, {"rmse"}),
               value(compress, {"ratio"}));
  if (const json* e = stepOutput(metrics, "btf-error")) {
    for (auto [key, label] : std::vector<std::pair<const char*, const char*>>{
             {"measured_vs_truth", "BTF measured vs truth (present)"},
             {"completed_vs_truth_missing", "BTF completed vs truth (hidden entries)"},
             {"completed_vs_truth_missing_seen", "  in seen texels"},
             {"completed_vs_truth_unseen", "  in never seen texels"},
             {"compressed_vs_measured", "BTF compressed vs measured (present)"}})
      if (e->contains(key))
        std::fprintf(out, "%-44s rel. %.3f, %.1f dB (RMSE %.3g)\n", label, value(e, {key, "relative_error"}),
                     value(e, {key, "psnr"}), value(e, {key, "rmse"}));
  }
  for (const json& env : metrics["environments"]) {
    const json* image = stepOutput(metrics, "image-" + env.get<std::string>());
    std::string e = env.get<std::string>();
    auto imageLine = [&](const std::string& label, const json* j) {
      std::fprintf(out, "%-44s %.2f dB, SSIM %.3f, dE00 %.2f\n", label.c_str(), value(j, {"psnr_srgb"}),
                   value(j, {"ssim"}), value(j, {"delta_e2000_mean"}));
    };
    imageLine("render vs truth (" + e + ")", image);
    if (const json* noise = stepOutput(metrics, "noise-" + e)) imageLine("  noise floor (truth vs truth, next seed)", noise);
  }
  double total = 0, peak = 0;
  for (const json& s : metrics["steps"]) total += s["seconds"].get<double>(), peak = std::max(peak, s["peak_memory_mb"].get<double>());
  std::fprintf(out, "%-44s %.1f s, peak %.0f MB\n", "total time", total, peak);
}

void checkCsvColumns(const fs::path& csv, const std::vector<std::string>& columns) {
  std::string text = readFile(csv);
  std::string header = text.substr(0, text.find('\n'));
  if (!header.empty() && header.back() == '\r') header.pop_back();
  std::vector<std::string> names;
  std::stringstream ss(header);
  for (std::string name; std::getline(ss, name, ',');) names.push_back(name);
  for (const std::string& c : columns)
    if (std::find(names.begin(), names.end(), c) == names.end())
      throw InputError(csv.string() + ": no column '" + c + "' in its header");
  if (text.find('\n') == std::string::npos || text.find_first_not_of("\r\n", text.find('\n')) == std::string::npos)
    throw InputError(csv.string() + ": no rows");
}

fs::path writeReport(const fs::path& folder, const ReportOptions& options) {
  fs::path metricsPath = folder / "metrics.json";
  json metrics = readJsonFile(metricsPath);
  if (!metrics.contains("steps")) throw InputError(metricsPath.string() + ": key 'steps': missing");
  fs::path assets = folder / "report";
  fs::create_directories(assets);
  if (fs::exists(folder / "capture" / "rig.json")) writeCaptureMosaic(folder / "capture", assets / "capture.png");
  writeMaskMosaic(folder / "recon" / "masks", assets / "masks.png");
  // Plots by matplotlib (Debian's python3-matplotlib).
  bool plotted = plot("plot_stages.py", {metricsPath.string()}, assets / "stages.png");
  fs::path rd = options.rateDistortion, completion = options.completion;
  if (rd.empty() && fs::exists(folder / "bench" / "rate_distortion.csv")) rd = folder / "bench" / "rate_distortion.csv";
  if (completion.empty() && fs::exists(folder / "bench" / "completion.csv")) completion = folder / "bench" / "completion.csv";
  if (!rd.empty()) checkCsvColumns(rd, {"codec", "ratio", "psnr"});
  if (!completion.empty()) checkCsvColumns(completion, {"pattern", "fraction", "method", "relative_rmse_hidden"});
  bool rdPlotted = !rd.empty() && plot("plot_benchmarks.py", {"rd", rd.string()}, assets / "rate_distortion.png");
  bool completionPlotted =
      !completion.empty() && plot("plot_benchmarks.py", {"completion", completion.string()}, assets / "completion.png");

  const json* geom = stepOutput(metrics, "geometry");
  const json* fit = stepOutput(metrics, "btf-fit");
  const json* complete = stepOutput(metrics, "btf-complete");
  const json* compress = stepOutput(metrics, "btf-compress");
  const json* btfError = stepOutput(metrics, "btf-error");
  // The colour bar of the error-coloured hull's render: the range geom coloured with (metres).
  double colourMax = std::nan("");
  if (geom && geom->contains("colored_reconstruction")) colourMax = (*geom)["colored_reconstruction"]["range"][1].get<double>();
  bool colourBar = std::isfinite(colourMax) &&
                   plot("plot_benchmarks.py", {"colorbar", "0", std::to_string(1e3 * colourMax), "distance to the ground truth (mm)"},
                        assets / "hull_error_colorbar.png");
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>Dome report</title><style>"
       "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#eee}td:first-child{text-align:left}"
       "figure{display:inline-block;margin:6px}figcaption{font-size:small;text-align:center}</style></head><body>";
  h << "<h1>Dome: pipeline report</h1><p>Run folder: <code>" << folder.string() << "</code></p>";
  h << "<h2>Capture</h2>" << embed(assets / "capture.png", "rows: lights, columns: cameras (exposure +1 stop)");
  h << "<h2>Silhouettes</h2>" << embed(assets / "masks.png", "masks of the cameras under their own flash");
  h << "<h2>Geometry: hull against ground truth</h2>"
    << embed(folder / "renders" / "hull_error.png",
             "the hull coloured by its distance to the ground truth (viridis, 0 to " + number(1e3 * colourMax) +
                 " mm), path traced under the built-in sky");
  if (colourBar) h << embed(assets / "hull_error_colorbar.png", "colour scale");
  h << "<table><tr><th>metric</th><th>value</th></tr>";
  for (auto [name, path, scale, unit] : std::vector<std::tuple<const char*, std::vector<const char*>, double, const char*>>{
           {"accuracy mean (hull to truth)", {"accuracy", "mean"}, 1e3, "mm"},
           {"accuracy RMS", {"accuracy", "rms"}, 1e3, "mm"},
           {"completeness mean (observed truth to hull)", {"completeness", "mean"}, 1e3, "mm"},
           {"Chamfer L1", {"chamfer_l1"}, 1e3, "mm"},
           {"Hausdorff", {"hausdorff"}, 1e3, "mm"},
           {"Hausdorff 95%", {"hausdorff_95"}, 1e3, "mm"},
           {"F-score at tau", {"f_score"}, 1, ""},
           {"tau", {"tau"}, 1e3, "mm"},
           {"normal consistency", {"normal_consistency"}, 1, ""},
           {"volume IoU", {"volume_iou", "iou"}, 1, ""}}) {
    double v = value(geom, path);
    h << "<tr><td>" << name << "</td><td>" << number(v * scale) << " " << unit << "</td></tr>";
  }
  h << "</table>";
  h << "<h2>BTF</h2><table><tr><th>metric</th><th>value</th></tr>";
  h << "<tr><td>atlas</td><td>" << number(value(fit, {"parameterisation", "width"})) << " x "
    << number(value(fit, {"parameterisation", "height"})) << ", " << number(value(fit, {"parameterisation", "charts"}))
    << " charts</td></tr>";
  h << "<tr><td>covered texels</td><td>" << number(value(fit, {"measurement", "covered_texels"}), 8) << "</td></tr>";
  h << "<tr><td>complete texels (nothing hidden)</td><td>" << number(value(fit, {"measurement", "complete_texels"}), 8) << "</td></tr>";
  h << "<tr><td>entries missing</td><td>" << number(100 * value(fit, {"measurement", "missing_fraction"})) << " %</td></tr>";
  for (const auto& [reason, share] : missingShares(fit))
    h << "<tr><td>&nbsp;&nbsp;" << reason << "</td><td>" << number(100 * share) << " %</td></tr>";
  h << "<tr><td>completion (" << (complete && complete->contains("method") ? (*complete)["method"].get<std::string>() : "?")
    << "): model RMSE on its training entries</td><td>"
    << number(complete && complete->contains("model_rmse") ? value(complete, {"model_rmse"}) : value(complete, {"lpca_rmse"}))
    << "</td></tr>";
  h << "<tr><td>LPCA compression: RMSE / PSNR / ratio</td><td>" << number(value(compress, {"rmse"})) << " / "
    << number(value(compress, {"psnr"})) << " dB / " << number(value(compress, {"ratio"})) << "</td></tr></table>";
  if (btfError) {
    h << "<h3>Where the BTF's error comes from</h3><p>Against the ground-truth BTF: the ground-truth material "
         "evaluated at the closest ground-truth point of every hull texel, for every (light, view) pair of the "
         "layout in the texel's frame (stored as f cos theta_l, with the ground truth's own shadowing and masking); "
         "over interior and edge texels ("
      << number(value(btfError, {"truth", "evaluated_texels"}), 8) << "), the hull "
      << number(1e3 * value(btfError, {"truth", "surface_distance_mean"})) << " mm from the truth on average.</p>";
    h << "<table><tr><th>stage</th><th>entries</th><th>RMSE</th><th>relative error</th><th>PSNR (dB)</th>"
         "<th>mean truth / test</th></tr>";
    auto row = [&](const json& e, const std::string& label) {
      h << "<tr><td>" << label << "</td><td>" << number(value(&e, {"entries"}), 10) << "</td><td>"
        << number(value(&e, {"rmse"})) << "</td><td>" << number(value(&e, {"relative_error"})) << "</td><td>"
        << number(value(&e, {"psnr"})) << "</td><td>" << number(value(&e, {"mean_reference"})) << " / "
        << number(value(&e, {"mean_test"})) << "</td></tr>";
    };
    for (auto [key, label] : std::vector<std::pair<const char*, const char*>>{
             {"measured_vs_truth", "measured vs truth (present entries)"},
             {"completed_vs_truth_missing", "completed vs truth (entries the measurement misses)"},
             {"completed_vs_truth_missing_seen", "&nbsp;&nbsp;of them in texels seen at least once (occlusion, shadowing, coverage)"},
             {"completed_vs_truth_unseen", "&nbsp;&nbsp;of them in texels never seen (no entry of their own)"},
             {"completed_vs_truth", "completed vs truth (all entries)"},
             {"compressed_vs_measured", "compressed (LPCA decoded) vs measured (present entries)"},
             {"compressed_vs_truth", "compressed vs truth (all entries)"}}) {
      if (!btfError->contains(key)) continue;
      row((*btfError)[key], label);
      // The seen texels' missing entries by why the measurement missed them.
      if (std::string(key) == "completed_vs_truth_missing_seen" &&
          btfError->contains("completed_vs_truth_missing_seen_by_reason"))
        for (const auto& [reason, e] : (*btfError)["completed_vs_truth_missing_seen_by_reason"].items())
          row(e, "&nbsp;&nbsp;&nbsp;&nbsp;" + reason);
    }
    h << "</table>";
  }
  if (rdPlotted || completionPlotted) h << "<h3>Benchmarks</h3>";
  if (rdPlotted)
    h << embed(assets / "rate_distortion.png", "rate-distortion of the codecs (" + rd.filename().string() + ")");
  if (completionPlotted)
    h << embed(assets / "completion.png",
               "completion: known entries of complete texels hidden, completed per method, error on the hidden "
               "entries (" + completion.filename().string() + ")");
  h << "<h2>Renders from a camera not in the rig</h2>";
  for (const json& env : metrics["environments"]) {
    std::string e = env.get<std::string>();
    const json* image = stepOutput(metrics, "image-" + e);
    h << "<h3>" << (e == "point" ? std::string("a point light that is not a flash (novel light)") : "environment: " + e) << "</h3>"
      << embed(folder / "renders" / ("recon_" + e + ".png"), "reconstruction (hull + LPCA BTF)")
      << embed(folder / "renders" / ("truth_" + e + ".png"), "ground truth")
      << embed(folder / "renders" / ("error_" + e + ".png"), "error (CIEDE2000, viridis)");
    h << "<table><tr><th>on the object's pixels</th><th>RMSE</th><th>relMSE</th><th>PSNR linear</th><th>PSNR sRGB</th>"
         "<th>SSIM</th><th>CIEDE2000 mean</th></tr>";
    auto imageRow = [&](const json* j, const std::string& label) {
      h << "<tr><td>" << label << "</td><td>" << number(value(j, {"rmse"})) << "</td><td>"
        << number(value(j, {"rel_mse"})) << "</td><td>" << number(value(j, {"psnr_linear"})) << "</td><td>"
        << number(value(j, {"psnr_srgb"})) << "</td><td>" << number(value(j, {"ssim"})) << "</td><td>"
        << number(value(j, {"delta_e2000_mean"})) << "</td></tr>";
    };
    imageRow(image, "reconstruction vs ground truth");
    if (const json* noise = stepOutput(metrics, "noise-" + e))
      imageRow(noise, "ground truth vs ground truth with the next seed (Monte Carlo noise floor at this spp)");
    h << "</table>";
  }
  h << "<h2>Time and memory per stage</h2>";
  if (plotted) h << embed(assets / "stages.png", "wall time and peak resident memory of each stage's process");
  h << "<table><tr><th>stage</th><th>wall (s)</th><th>CPU (s)</th><th>peak memory (MB)</th></tr>";
  for (const json& s : metrics["steps"])
    h << "<tr><td>" << s["name"].get<std::string>() << "</td><td>" << number(s["seconds"].get<double>()) << "</td><td>"
      << number(s["cpu_seconds"].get<double>()) << "</td><td>" << number(s["peak_memory_mb"].get<double>()) << "</td></tr>";
  h << "</table><p>Figures: <code>metrics.json</code> beside this page.</p></body></html>\n";
  fs::path report = folder / "report.html";
  writeFileAtomically(report, h.str());
  return report;
}

}  // namespace dome::eval
