// dome-btf: BTF files, compression, completion, UBO2014 import/export and
// the compression benchmarks; `fit` (measurement from captures) is in fit_command.cpp.
#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"
#include "dome/btf/completion.h"
#include "dome/btf/completion_benchmark.h"
#include "dome/btf/lpca.h"
#include "dome/btf/lpca_stream.h"
#include "dome/btf/synthetic.h"
#include "dome/btf/ubo2014.h"
#include "dome/cli/tool.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"
#include "dome/datasets/random.h"

#include <nlohmann/json.hpp>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <sstream>

using nlohmann::json;
namespace fs = std::filesystem;

namespace dome::btf {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void print(const cli::CommonOptions& common, const json& figures, const std::string& text) {
  if (common.json)
    std::cout << figures.dump(2) << "\n";
  else
    std::cout << text;
}

Btf loadRaw(const std::string& path) {
  if (btfFileKind(path) == "compressed") return decodeCompressed(readCompressedBtf(path));
  return readBtf(path);
}

struct CodecArgs {
  std::string codec = "lpca";
  int clusters = 16, components = 8, chroma = -1, maxIterations = 40, maxEntries = 2048, powerIterations = 0, reducedRank = 0;
  double tolerance = 1e-4;
  bool half = false;
};

void addCodecOptions(CLI::App* app, CodecArgs& a) {
  app->add_option("--codec", a.codec, "lpca | pca | perview | fmf | analytic")
      ->check(CLI::IsMember({"lpca", "pca", "perview", "fmf", "analytic"}));
  app->add_option("-k,--clusters", a.clusters, "LPCA clusters K")->check(dome::cli::positive());
  app->add_option("-c,--components", a.components, "Components C (lpca, pca, perview; fmf: luminance)")->check(dome::cli::positive());
  app->add_option("--chroma-components", a.chroma, "fmf: components of each chroma channel (-1: as --components)");
  app->add_option("--max-iterations", a.maxIterations, "LPCA iteration limit")->check(dome::cli::positive());
  app->add_option("--power-iterations", a.powerIterations, "LPCA: power iterations of the randomised SVD pre-reduction");
  app->add_option("--reduced-rank", a.reducedRank, "LPCA: pre-reduction rank (0: K (C + 1) + 32)");
  app->add_option("--tolerance", a.tolerance, "LPCA: stop when the relative error decrease falls below this");
  app->add_option("--max-entries", a.maxEntries, "analytic: entries per texel used in the fit");
  app->add_flag("--half", a.half, "Store the factors as half floats");
}

json codecParams(const CodecArgs& a, uint64_t seed) {
  json p = {{"seed", seed}, {"half", a.half}};
  if (a.codec == "lpca") {
    p["clusters"] = a.clusters;
    p["components"] = a.components;
    p["max_iterations"] = a.maxIterations;
    p["tolerance"] = a.tolerance;
    p["power_iterations"] = a.powerIterations;
    p["reduced_rank"] = a.reducedRank;
  } else if (a.codec == "fmf") {
    p["components"] = a.components;
    p["chroma_components"] = a.chroma < 0 ? a.components : a.chroma;
  } else if (a.codec == "analytic") {
    p["max_entries"] = a.maxEntries;
  } else {
    p["components"] = a.components;
  }
  return p;
}

// ---- bench helpers ----

struct BenchArgs {
  std::string what = "lpca";
  int size = 128, rings = 7, materials = 4, plainIterations = 0;
  std::string codecs = "lpca,pca,perview,fmf,analytic";
  std::string input;
  std::string masks;  // completion: a measured BTF whose incomplete texels' masks are hidden too
  double ridge = CompletionOptions{}.ridge;  // completion: LPCA's ridge weight
  bool ridgeFromData = false;
  std::string save;   // rd: folder for the reference and every compressed BTF
  size_t benchTexels = 4096;   // completion: seen texels sampled from the input
  double texelFraction = 0.5;  // completion: texels whose entries are hidden
};

Btf benchBtf(const BenchArgs& b, uint64_t seed) {
  if (!b.input.empty()) return loadRaw(b.input);
  SyntheticBtfSpec spec;
  spec.width = spec.height = b.size;
  spec.lights = spec.views = bonnLayout(b.rings);
  spec.materials = b.materials;
  spec.seed = seed;
  return syntheticBtf(spec);
}

json benchLpca(const BenchArgs& b, const CodecArgs& a, const cli::CommonOptions& common) {
  auto t = std::chrono::steady_clock::now();
  Btf btf = benchBtf(b, common.seed);
  RowMatrixXf x = texelMatrix(btf);
  double prepare = secondsSince(t);
  LpcaOptions options;
  options.clusters = a.clusters;
  options.components = a.components;
  options.maxIterations = a.maxIterations;
  options.tolerance = a.tolerance;
  options.seed = common.seed;
  options.powerIterations = a.powerIterations;
  options.reducedRank = a.reducedRank;
  std::clock_t cpu = std::clock();
  LpcaResult fast = fitLpca(x, options);
  double fastCpu = double(std::clock() - cpu) / CLOCKS_PER_SEC;
  json out;
  out["texels"] = x.rows();
  out["dimension"] = x.cols();
  out["clusters"] = a.clusters;
  out["components"] = a.components;
  out["prepare_seconds"] = prepare;
  out["fast"] = {{"seconds", fast.totalSeconds}, {"seed_seconds", fast.seedSeconds},
                 {"reduction_seconds", fast.reductionSeconds}, {"iteration_seconds", fast.iterationSeconds},
                 {"iterations", fast.iterations}, {"reduced_rank", fast.reducedRank}, {"rmse", fast.rmse},
                 {"rmse_per_iteration", fast.rmsePerIteration}, {"cpu_seconds", fastCpu}};
  LpcaOptions plainOptions = options;
  bool truncated = b.plainIterations > 0 && b.plainIterations < options.maxIterations;
  if (truncated) plainOptions.maxIterations = b.plainIterations;
  if (!common.quiet) std::fprintf(stderr, "fast LPCA: %.2f s, %d iterations; running the plain loop...\n", fast.totalSeconds, fast.iterations);
  cpu = std::clock();
  LpcaResult plain = fitLpcaPlain(x, plainOptions);
  double plainCpu = double(std::clock() - cpu) / CLOCKS_PER_SEC;
  double perIteration = plain.iterationSeconds / std::max(1, plain.iterations);
  bool converged = !truncated || plain.iterations < plainOptions.maxIterations;
  // A truncated plain run is extrapolated to the iteration count the fast run needed.
  double plainSeconds = converged ? plain.totalSeconds : plain.seedSeconds + perIteration * std::max(fast.iterations, plain.iterations);
  // CPU seconds scale the same way (seeding is a small part of either).
  double plainCpuTotal = converged ? plainCpu : plainCpu * plainSeconds / std::max(1e-9, plain.totalSeconds);
  out["plain"] = {{"seconds", plainSeconds}, {"cpu_seconds", plainCpuTotal}, {"measured_seconds", plain.totalSeconds}, {"iterations_run", plain.iterations},
                  {"seconds_per_iteration", perIteration}, {"extrapolated", !converged}, {"rmse", plain.rmse},
                  {"rmse_per_iteration", plain.rmsePerIteration}};
  out["speedup"] = plainSeconds / fast.totalSeconds;
  out["cpu_speedup"] = plainCpuTotal / fastCpu;
  out["threads"] = omp_get_max_threads();
  out["rmse_ratio"] = fast.rmse / plain.rmse;
  return out;
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

// The missing masks of a measured BTF's texels that have both present and
// missing entries (at most `cap`, a seeded reservoir sample in atlas order),
// read mask rows only, in chunks.
std::vector<std::vector<uint8_t>> measuredMasks(const std::string& path, const Btf& like, size_t cap, uint64_t seed) {
  BtfReader reader(path);
  if (!sameDirections(reader.lights(), like.lights) || !sameDirections(reader.views(), like.views))
    throw InputError(path + ": --masks: its light and view layouts differ from the benchmark BTF's");
  const size_t n = size_t(reader.width()) * size_t(reader.height()), e = like.entriesPerTexel();
  const size_t chunk = std::max<size_t>(1, (size_t(32) << 20) / std::max<size_t>(1, e));
  std::vector<std::vector<uint8_t>> masks;
  std::vector<uint8_t> rows;
  Rng rng(hashSeed(seed, 0x6d61736bULL));
  size_t seen = 0;
  for (size_t first = 0; first < n; first += chunk) {
    const size_t count = std::min(chunk, n - first);
    rows.resize(count * e);
    reader.archive().readRows("missing", first, count, rows.data());
    for (size_t t = 0; t < count; ++t) {
      const uint8_t* m = &rows[t * e];
      const size_t missing = size_t(std::count_if(m, m + e, [](uint8_t x) { return x != 0; }));
      if (missing == 0 || missing == e) continue;
      if (masks.size() < cap) {
        masks.emplace_back(m, m + e);
      } else if (size_t j = rng.uniformInt(uint32_t(seen + 1)); j < cap) {
        masks[j].assign(m, m + e);
      }
      ++seen;
    }
  }
  if (masks.empty()) throw InputError(path + ": --masks: no texel has both present and missing entries");
  return masks;
}

// Completion benchmark (completion_benchmark.h): CSV rows.
void benchCompletion(const BenchArgs& b, const CodecArgs& a, const cli::CommonOptions& common) {
  Btf input = benchBtf(b, common.seed);
  CompletionBenchmarkOptions options;
  if (!b.masks.empty()) options.masks = measuredMasks(b.masks, input, 4096, common.seed);
  options.completion.lpca.clusters = a.clusters;
  options.completion.lpca.components = a.components;
  options.completion.lpca.seed = common.seed;
  options.completion.ridge = b.ridge;
  options.completion.ridgeFromData = b.ridgeFromData;
  options.maxTexels = b.benchTexels;
  options.texelFraction = b.texelFraction;
  options.seed = common.seed;
  std::cout << "pattern,fraction,method,hidden_entries,rmse_hidden,relative_rmse_hidden,compression_rmse_hidden,"
               "completion_over_compression,seconds,note\n";
  benchmarkCompletion(input, options, [](const CompletionBenchmarkRow& r) {
    std::string note = r.note;
    std::replace(note.begin(), note.end(), ',', ';');
    if (r.skipped)
      std::printf("%s,%.3f,%s,%zu,,,,,%.3f,skipped: %s\n", r.pattern.c_str(), r.fraction, r.method.c_str(), r.hiddenEntries,
                  r.seconds, note.c_str());
    else
      std::printf("%s,%.3f,%s,%zu,%.6g,%.6g,%.6g,%.4g,%.3f,\n", r.pattern.c_str(), r.fraction, r.method.c_str(),
                  r.hiddenEntries, r.rmse, r.relativeRmse, r.compressionRmse,
                  r.rmse / std::max(1e-30, r.compressionRmse), r.seconds);
    std::fflush(stdout);
  });
}

// Rate-distortion: CSV rows codec,params,bytes,ratio,rmse,psnr,encode_s,decode_s
void benchRateDistortion(const BenchArgs& b, const CodecArgs& a, const cli::CommonOptions& common) {
  Btf truth = benchBtf(b, common.seed);
  double rawBytes = double(truth.texelCount() * truth.dimension() * 2);  // half floats
  if (!b.save.empty()) {
    fs::create_directories(b.save);
    writeBtf(fs::path(b.save) / "reference.btf", truth);
  }
  std::cout << "codec,params,bytes,ratio,rmse,psnr,encode_seconds,decode_seconds,file\n";
  int index = 0;
  for (const std::string& codec : splitList(b.codecs)) {
    std::vector<json> sweep;
    if (codec == "lpca") {
      for (int k : {1, 4, 8, 16, 32})
        for (int c : {2, 4, 8, 16}) sweep.push_back({{"clusters", k}, {"components", c}, {"seed", common.seed}});
    } else if (codec == "pca" || codec == "perview") {
      for (int c : {2, 4, 8, 16, 32, 64}) sweep.push_back({{"components", c}, {"seed", common.seed}});
    } else if (codec == "fmf") {
      for (int c : {2, 4, 8, 16, 32, 64}) sweep.push_back({{"components", c}, {"chroma_components", std::max(1, c / 2)}, {"seed", common.seed}});
    } else if (codec == "analytic") {
      sweep.push_back({{"max_entries", a.maxEntries}});
    } else {
      throw InputError("unknown codec '" + codec + "' in --codecs");
    }
    for (const json& p : sweep) {
      auto codecImpl = makeCodec(codec, p);
      auto t = std::chrono::steady_clock::now();
      CompressedBtf c = codecImpl->encode(truth);
      double enc = secondsSince(t);
      t = std::chrono::steady_clock::now();
      Btf decoded = codecImpl->decode(c);
      double dec = secondsSince(t);
      BtfError e = compareBtf(truth, decoded);
      // One CSV field: commas become semicolons, quotes are doubled.
      std::string params;
      for (char ch : p.dump()) {
        if (ch == ',') ch = ';';
        if (ch == '"') params += '"';
        params += ch;
      }
      std::string file;
      if (!b.save.empty()) {
        file = codec + "-" + std::to_string(index++) + ".btf";
        writeCompressedBtf(fs::path(b.save) / file, c);
      }
      std::printf("%s,\"%s\",%zu,%.4f,%.6g,%.3f,%.3f,%.3f,%s\n", codec.c_str(), params.c_str(), c.sizeBytes(),
                  rawBytes / double(c.sizeBytes()), e.rmse, e.psnr, enc, dec, file.c_str());
      std::fflush(stdout);
    }
  }
}

}  // namespace
}  // namespace dome::btf

namespace dome::btf {
#ifdef DOME_BTF_HAVE_FIT
void addFitCommand(CLI::App& app);  // fit_command.cpp
#endif
void addCompleteCommand(CLI::App& app);  // complete_command.cpp
}

int runBtfTool(int argc, char** argv) {
  using namespace dome;
  using namespace dome::btf;
  CLI::App app{"dome-btf: BTF files, LPCA compression, completion, baseline codecs, UBO2014 import/export, benchmarks",
               "dome-btf"};
  cli::configureApp(app);
  app.require_subcommand(1);
  cli::CommonOptions common;
#ifdef DOME_BTF_HAVE_FIT
  addFitCommand(app);
#endif
  addCompleteCommand(app);

  // info
  std::string infoPath;
  bool noVerify = false;
  CLI::App* info = app.add_subcommand("info", "Print what a BTF file holds (checks sizes and checksums)");
  info->add_option("file", infoPath, "BTF file (folder)")->required();
  info->add_flag("--no-verify", noVerify, "Skip the checksum pass (sizes are still checked)");
  cli::addJsonOption(*info, common);
  cli::addQuietOption(*info, common);
  info->callback([&] {
    json j = btfFileInfo(infoPath, !noVerify);
    std::ostringstream text;
    text << infoPath << ": " << j.value("kind", "?") << " BTF, format " << j["format"].get<std::string>() << " v"
         << j["format_version"] << "\n";
    if (j.contains("codec")) text << "  codec: " << j["codec"].get<std::string>() << " " << j["codec_params"].dump() << "\n";
    text << "  atlas: " << j["width"] << " x " << j["height"] << " texels\n";
    text << "  lights: " << j["light_count"] << " (" << j["light_layout"].get<std::string>() << "), views: " << j["view_count"]
         << " (" << j["view_layout"].get<std::string>() << ")\n";
    text << "  quantity: " << j["quantity"].get<std::string>() << " (f_r * cos theta_l, linear RGB)\n";
    for (auto& [name, a] : j["arrays"].items()) text << "  array " << name << ": " << a["dtype"].get<std::string>() << " " << a["shape"].dump() << "\n";
    text << "  data bytes: " << j["data_bytes"] << (j["checksums_verified"].get<bool>() ? " (checksums verified)" : "") << "\n";
    if (j.contains("missing_entries"))
      text << "  missing entries: " << j["missing_entries"] << " (" << j["missing_fraction"].get<double>() * 100 << "%), incomplete texels: "
           << j["incomplete_texels"] << "\n";
    if (j.contains("missing_by_reason"))
      for (auto& [reason, count] : j["missing_by_reason"].items()) text << "    " << reason << ": " << count << "\n";
    if (j.contains("completed"))
      text << "  completed: " << (j["completed"].get<bool>() ? "yes (missing entries filled by `dome-btf complete`; the mask records which)" : "no")
           << "\n";
    print(common, j, text.str());
  });

  // compress
  std::string inPath, outPath;
  CodecArgs codecArgs;
  CLI::App* compress = app.add_subcommand("compress", "Compress a BTF with one codec");
  compress->add_option("input", inPath, "Raw BTF file")->required();
  compress->add_option("output", outPath, "Compressed BTF file to write")->required();
  addCodecOptions(compress, codecArgs);
  bool stream = false;
  size_t sampleTexels = 16384, chunkTexels = 1024;
  compress->add_flag("--stream", stream,
                     "lpca: fit on a sample of texels, encode the file chunk by chunk (BTFs larger than memory; "
                     "chosen by itself when the BTF would not fit in --memory)");
  compress->add_option("--sample-texels", sampleTexels, "--stream: texels the model is fitted on")->check(dome::cli::positive())->capture_default_str();
  compress->add_option("--chunk-texels", chunkTexels, "--stream: texels read and encoded at a time")->check(dome::cli::positive())->capture_default_str();
  for (auto* f : {&cli::addQuietOption, &cli::addJsonOption, &cli::addSeedOption, &cli::addThreadsOption,
                  &cli::addMemoryOption})
    f(*compress, common);
  compress->callback([&] {
    cli::applyThreads(common);
    if (!stream && btfFileKind(inPath) == "raw") {
      // In memory the codec holds the half floats, a float copy and a decode
      // beside them: about 12 bytes per value.
      BtfReader reader(inPath);
      const double values = double(reader.width()) * double(reader.height()) * 3.0 *
                            double(reader.lights().size() * reader.views().size());
      const double need = 12.0 * values;
      if (need > double(common.memoryBytes())) {
        if (codecArgs.codec != "lpca")
          throw InputError(inPath + ": compressing it in memory needs about " + std::to_string(need / 1e9) +
                           " GB, more than --memory " + std::to_string(common.memoryGb) +
                           ": raise --memory, or use --codec lpca, which streams");
        if (!common.quiet)
          std::fprintf(stderr, "dome-btf compress: %s needs about %.1f GB in memory (--memory %.1f): streaming it\n",
                       inPath.c_str(), need / 1e9, common.memoryGb);
        stream = true;
      }
    }
    if (stream) {
      if (codecArgs.codec != "lpca") throw InputError("--stream is for --codec lpca");
      if (btfFileKind(inPath) != "raw") throw InputError(inPath + ": --stream reads a raw BTF");
      StreamingLpcaOptions o;
      o.lpca.clusters = codecArgs.clusters;
      o.lpca.components = codecArgs.components;
      o.lpca.maxIterations = codecArgs.maxIterations;
      o.lpca.tolerance = codecArgs.tolerance;
      o.lpca.powerIterations = codecArgs.powerIterations;
      o.lpca.reducedRank = codecArgs.reducedRank;
      o.lpca.seed = common.seed;
      // The sample is held as floats: at most half the budget.
      BtfReader header(inPath);
      const size_t rowBytes = 12 * header.lights().size() * header.views().size();
      const size_t fits = common.memoryBytes() / 2 / std::max<size_t>(1, rowBytes);
      if (fits < size_t(codecArgs.clusters) * size_t(codecArgs.components + 1))
        throw InputError(inPath + ": a sample of " + std::to_string(codecArgs.clusters * (codecArgs.components + 1)) +
                         " texels (K (C + 1)) does not fit in --memory " + std::to_string(common.memoryGb) +
                         " GB: raise --memory");
      o.sampleTexels = std::min(sampleTexels, fits);
      o.chunkTexels = chunkTexels;
      o.half = codecArgs.half;
      ProgressBar bar("lpca iterations", size_t(codecArgs.maxIterations), common.quiet);
      o.lpca.progress = &bar;
      StreamingLpcaReport r = compressLpcaStreaming(inPath, outPath, o);
      bar.finish();
      BtfReader reader(inPath);
      double raw = double(r.texels) * 6.0 * double(reader.lights().size() * reader.views().size());
      json j = {{"codec", "lpca"}, {"streamed", true}, {"bytes", r.sizeBytes}, {"ratio", raw / double(r.sizeBytes)},
                {"rmse", r.rmse}, {"fit_rmse", r.fitRmse}, {"sampled_texels", r.sampled}, {"chunks", r.chunks},
                {"iterations", r.iterations}, {"fit_seconds", r.fitSeconds}, {"encode_seconds", r.encodeSeconds}};
      std::ostringstream text;
      text << "lpca (streamed, fitted on " << r.sampled << " of " << r.texels << " texels, " << r.chunks << " chunks): "
           << r.sizeBytes << " bytes (ratio " << raw / double(r.sizeBytes) << " to half floats), RMSE " << r.rmse << ", "
           << r.fitSeconds + r.encodeSeconds << " s\n";
      return print(common, j, text.str());
    }
    Btf btf = loadRaw(inPath);
    if (!btf.usable() && !common.quiet) std::fprintf(stderr, "warning: %s has missing entries; run `dome-btf complete` first\n", inPath.c_str());
    auto codec = makeCodec(codecArgs.codec, codecParams(codecArgs, common.seed));
    ProgressBar bar("lpca iterations", size_t(codecArgs.maxIterations), common.quiet || codecArgs.codec != "lpca");
    codec->progress = &bar;
    auto t = std::chrono::steady_clock::now();
    CompressedBtf c = codec->encode(btf);
    bar.finish();
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    writeCompressedBtf(outPath, c);
    BtfError e = compareBtf(btf, codec->decode(c));
    double raw = double(btf.texelCount() * btf.dimension() * 2);
    json j = {{"codec", c.codec}, {"params", c.params}, {"bytes", c.sizeBytes()}, {"ratio", raw / double(c.sizeBytes())},
              {"rmse", e.rmse}, {"psnr", e.psnr}, {"encode_seconds", seconds}};
    std::ostringstream text;
    text << c.codec << ": " << c.sizeBytes() << " bytes (ratio " << raw / double(c.sizeBytes()) << " to half floats), RMSE " << e.rmse
         << ", PSNR " << e.psnr << " dB, " << seconds << " s\n";
    print(common, j, text.str());
  });

  // decompress
  CLI::App* decompress = app.add_subcommand("decompress", "Decode a compressed BTF into a raw one");
  decompress->add_option("input", inPath, "Compressed BTF file")->required();
  decompress->add_option("output", outPath, "Raw BTF file to write")->required();
  // -q everywhere, as every tool documents, though these print no progress.
  cli::addQuietOption(*decompress, common);
  decompress->callback([&] { writeBtf(outPath, decodeCompressed(readCompressedBtf(inPath))); });

  // import / export
  bool keepCompressed = false;
  CLI::App* import = app.add_subcommand("import", "Read a Bonn UBO2014 .btf file (DFMF / FMF)");
  import->add_option("input", inPath, "UBO2014 .btf file")->required();
  import->add_option("output", outPath, "BTF file to write")->required();
  import->add_flag("--compressed", keepCompressed, "Keep the factors (an fmf compressed BTF) instead of decoding");
  cli::addQuietOption(*import, common);
  import->callback([&] {
    UboBtf ubo = readUbo2014(inPath);
    if (keepCompressed) {
      if (ubo.cosineInData == 0) throw InputError(inPath + ": the data lack cos(theta_l); import without --compressed to add it");
      writeCompressedBtf(outPath, compressedFromUbo(ubo, inPath));
    } else {
      writeBtf(outPath, btfFromUbo(ubo, inPath));
    }
  });
  int exportComponents = 16, exportChroma = 8;
  std::string precision = "half";
  CLI::App* exportCmd = app.add_subcommand("export", "Write a BTF as a Bonn UBO2014 DFMF file (colour model 11)");
  exportCmd->add_option("input", inPath, "BTF file")->required();
  exportCmd->add_option("output", outPath, "UBO2014 .btf file to write")->required();
  exportCmd->add_option("-c,--components", exportComponents, "Luminance components")->check(dome::cli::positive());
  exportCmd->add_option("--chroma-components", exportChroma, "Components of each chroma channel")->check(dome::cli::positive());
  exportCmd->add_option("--precision", precision, "half | float | double")->check(CLI::IsMember({"half", "float", "double"}));
  cli::addQuietOption(*exportCmd, common);
  exportCmd->callback([&] {
    Btf btf = loadRaw(inPath);
    int size = precision == "half" ? 2 : precision == "float" ? 4 : 8;
    writeUbo2014(outPath, uboFromBtf(btf, exportComponents, exportChroma, size));
  });

  // synth
  dome::btf::SyntheticBtfSpec spec;
  int synthSize = 32, synthRings = 10;
  CLI::App* synth = app.add_subcommand("synth", "Write a synthetic BTF (mixture of Lambert + GGX materials with self-shadowing)");
  synth->add_option("output", outPath, "Raw BTF file to write")->required();
  synth->add_option("--size", synthSize, "Atlas width = height in texels")->check(dome::cli::positive());
  synth->add_option("--rings", synthRings, "Bonn dome rings for lights and views (10: 151 directions)")->check(CLI::Range(2, 10));
  synth->add_option("--materials", spec.materials, "Base materials")->check(dome::cli::positive());
  synth->add_option("--roughness-scale", spec.roughnessScale, "Multiply every GGX alpha (< 1: glossier)")->check(dome::cli::positive())->capture_default_str();
  synth->add_option("--specular-scale", spec.specularScale, "Multiply every GGX lobe scale")->check(dome::cli::nonNegative())->capture_default_str();
  cli::addSeedOption(*synth, common);
  cli::addQuietOption(*synth, common);
  synth->callback([&] {
    spec.width = spec.height = synthSize;
    spec.lights = spec.views = bonnLayout(synthRings);
    spec.seed = common.seed;
    writeBtf(outPath, syntheticBtf(spec));
  });

  // bench
  BenchArgs bench;
  CLI::App* benchCmd = app.add_subcommand("bench", "Benchmarks: lpca (fast vs plain speed), completion (CSV), rd (rate-distortion CSV)");
  benchCmd->add_option("--what", bench.what, "lpca | completion | rd")->check(CLI::IsMember({"lpca", "completion", "rd"}));
  benchCmd->add_option("--input", bench.input, "BTF file to use instead of a synthetic one");
  benchCmd->add_option("--masks", bench.masks,
                       "completion: also hide, on top of their own, the missing masks of this measured BTF's incomplete "
                       "texels (pattern 'measured'; same layouts)");
  benchCmd->add_option("--ridge", bench.ridge, "completion: LPCA ridge weight (as dome-btf complete)")->capture_default_str();
  benchCmd->add_option("--bench-texels", bench.benchTexels,
                       "completion: at most this many seen texels of the input, strided")
      ->check(dome::cli::positive());
  benchCmd->add_option("--texel-fraction", bench.texelFraction,
                       "completion: fraction of the texels whose present entries are hidden")
      ->check(CLI::Range(0.0, 1.0));
  benchCmd->add_flag("--ridge-from-data", bench.ridgeFromData, "completion: LPCA's probabilistic-PCA ridge (as dome-btf complete)");
  benchCmd->add_option("--size", bench.size, "Synthetic atlas width = height")->check(dome::cli::positive());
  benchCmd->add_option("--rings", bench.rings, "Synthetic: Bonn dome rings (7: 79 directions)")->check(CLI::Range(2, 10));
  benchCmd->add_option("--materials", bench.materials, "Synthetic: base materials")->check(dome::cli::positive());
  benchCmd->add_option("--plain-iterations", bench.plainIterations,
                       "lpca: run the plain loop at most this many iterations and extrapolate its time (0: to convergence)");
  benchCmd->add_option("--codecs", bench.codecs, "rd: comma-separated codecs");
  benchCmd->add_option("--save", bench.save, "rd: write the reference and every compressed BTF into this folder (for renders)");
  addCodecOptions(benchCmd, codecArgs);
  for (auto* f : {&cli::addQuietOption, &cli::addJsonOption, &cli::addSeedOption, &cli::addThreadsOption}) f(*benchCmd, common);
  benchCmd->callback([&] {
    cli::applyThreads(common);
    if (bench.what == "completion") return benchCompletion(bench, codecArgs, common);
    if (bench.what == "rd") return benchRateDistortion(bench, codecArgs, common);
    json j = benchLpca(bench, codecArgs, common);
    std::ostringstream text;
    text << "LPCA " << j["texels"] << " texels x " << j["dimension"] << " dims, K=" << j["clusters"] << " C=" << j["components"] << "\n"
         << "  fast:  " << j["fast"]["seconds"].get<double>() << " s (" << j["fast"]["iterations"] << " iterations, reduction "
         << j["fast"]["reduction_seconds"].get<double>() << " s), RMSE " << j["fast"]["rmse"].get<double>() << "\n"
         << "  plain: " << j["plain"]["seconds"].get<double>() << " s" << (j["plain"]["extrapolated"].get<bool>() ? " (extrapolated)" : "")
         << " (" << j["plain"]["iterations_run"] << " iterations run), RMSE " << j["plain"]["rmse"].get<double>() << "\n"
         << "  CPU seconds: fast " << j["fast"]["cpu_seconds"].get<double>() << ", plain " << j["plain"]["cpu_seconds"].get<double>() << "\n"
         << "  speedup " << j["speedup"].get<double>() << "x (CPU time " << j["cpu_speedup"].get<double>() << "x), RMSE ratio " << j["rmse_ratio"].get<double>() << "\n";
    print(common, j, text.str());
  });
  return cli::runApp(app, argc, argv);
}
