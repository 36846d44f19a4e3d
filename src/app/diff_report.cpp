#include "app/diff_report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/utf8.h"
#include "io/gallery_page.h"

namespace partsim {

namespace {

std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string sizeText(const Image& img) {
  return std::to_string(img.width) + "x" + std::to_string(img.height);
}

// The pixels --max-differing allows for an image of `pixels` pixels.
double allowedDiffering(const DiffOptions& o, std::size_t pixels) {
  return o.percent ? o.maxDiffering / 100.0 * static_cast<double>(pixels) : o.maxDiffering;
}

std::string limitText(const DiffOptions& o) {
  return o.percent ? fixed(o.maxDiffering, 2) + "%" : fixed(o.maxDiffering, 0);
}

// Each limit the compared pair breaks, in the order differing, psnr, ssim.
void checkLimits(FrameResult& r, const DiffOptions& o) {
  const bool countChecked = !o.minSsim || o.maxDifferingGiven;
  if (countChecked && static_cast<double>(r.m.differing) > allowedDiffering(o, r.m.pixels))
    r.failures.push_back(
        {"differing", "differing " + std::to_string(r.m.differing) + " > " + limitText(o)});
  if (r.m.psnr < o.minPsnr)
    r.failures.push_back(
        {"psnr", "psnr " + fixed(r.m.psnr, 2) + " < " + fixed(o.minPsnr, 2) + " dB"});
  if (o.minSsim && r.ssim && r.ssim->low < *o.minSsim)
    r.failures.push_back({"ssim", "ssim " + fixed(r.ssim->low, 4) + " at percentile " +
                                      fixed(o.ssimPercentile, 2) + " < " + fixed(*o.minSsim, 4)});
}

// Appends the code point cp as UTF-8 (cp < 0x10000 here: U+FFFD and controls).
void appendReplacement(std::string& out) { out += "\xEF\xBF\xBD"; }

// Walks `text` by UTF-8 character: `ascii(c, out)` for a byte < 0x80, a valid multi-byte
// character copied, an invalid byte as U+FFFD.
template <typename AsciiFn>
std::string escapeUtf8(std::string_view text, AsciiFn ascii) {
  std::string out;
  out.reserve(text.size() + 2);
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      ascii(static_cast<char>(c), out);
      ++i;
      continue;
    }
    const std::size_t n = utf8SequenceLength(text, i);
    if (n == 0) {
      appendReplacement(out);
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::string jsonNumber(double v, int digits) {
  return std::isfinite(v) ? fixed(v, digits) : std::string("null");
}

// A limit as given: "%g"-style, shortest form (0.5, 10, 1e-06).
std::string jsonLimit(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return std::isfinite(v) ? std::string(buf) : std::string("null");
}

std::string jsonOr(bool has, const std::string& value) { return has ? value : "null"; }

std::string jsonFailures(const FrameResult& r) {
  std::string s = "[";
  for (std::size_t i = 0; i < r.failures.size(); ++i)
    s += std::string(i ? ", " : "") + "{\"limit\": " + jsonString(r.failures[i].limit) +
         ", \"message\": " + jsonString(r.failures[i].message) + "}";
  return s + "]";
}

std::string jsonFrame(const FrameResult& r) {
  const bool c = r.compared, s = r.ssim.has_value();
  return "    {\"name\": " + jsonString(r.name) + ", \"result\": \"" +
         (r.pass() ? "pass" : "fail") + "\", \"compared\": " + (c ? "true" : "false") +
         ", \"psnr\": " + jsonOr(c, jsonNumber(r.m.psnr, 4)) +
         ", \"rmse\": " + jsonOr(c, jsonNumber(r.m.rmse, 4)) +
         ", \"max\": " + jsonOr(c, std::to_string(r.m.maxDiff)) +
         ", \"differing\": " + jsonOr(c, std::to_string(r.m.differing)) +
         ", \"pixels\": " + jsonOr(c, std::to_string(r.m.pixels)) +
         ", \"ssim\": " + jsonOr(s, s ? jsonNumber(r.ssim->mean, 6) : "") +
         ", \"ssim_low\": " + jsonOr(s, s ? jsonNumber(r.ssim->low, 6) : "") +
         ", \"failures\": " + jsonFailures(r) + "}";
}

std::string jsonLimits(const DiffOptions& o) {
  const bool countChecked = !o.minSsim || o.maxDifferingGiven;
  return "{\"threshold\": " + std::to_string(o.threshold) +
         ", \"aa\": " + (o.aaTolerant ? "true" : "false") +
         ", \"max_differing\": " + jsonOr(countChecked, jsonLimit(o.maxDiffering)) +
         ", \"max_differing_unit\": \"" + (o.percent ? "percent" : "pixels") + "\"" +
         ", \"min_psnr\": " + jsonOr(o.minPsnr > 0, jsonLimit(o.minPsnr)) +
         ", \"min_ssim\": " + jsonOr(o.minSsim.has_value(), jsonLimit(o.minSsim.value_or(0))) +
         ", \"ssim_percentile\": " + jsonLimit(o.ssimPercentile) + "}";
}

// "psnr=… rmse=… …" for a compared frame's JUnit <failure> body.
std::string metricsText(const FrameResult& r) {
  if (!r.compared) return r.reasonText();
  std::string s = formatMetrics(r.m);
  if (r.ssim) s += " ssim=" + fixed(r.ssim->mean, 4) + " ssim_low=" + fixed(r.ssim->low, 4);
  return s;
}

}  // namespace

std::string FrameResult::reasonText() const {
  std::string s;
  for (const auto& f : failures) s += (s.empty() ? "" : "; ") + f.message;
  return s;
}

std::string FrameResult::limitList() const {
  std::string s;
  for (const auto& f : failures) s += (s.empty() ? "" : ",") + f.limit;
  return s;
}

void evaluatePair(FrameResult& r, const Image& a, const Image& b, const DiffOptions& o) {
  if (a.width != b.width || a.height != b.height) {
    r.failures.push_back({"size", "sizes differ: A is " + sizeText(a) + ", B is " + sizeText(b)});
    return;
  }
  r.m = compareImages(a, b, DiffRule{o.threshold, o.aaTolerant});
  r.compared = true;
  if (o.minSsim) r.ssim = ssimStats(a, b, o.ssimPercentile);
  checkLimits(r, o);
}

std::size_t DiffRun::failed() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.pass() ? 0 : 1;
  return n;
}

std::size_t DiffRun::missing() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += (f.inA && f.inB) ? 0 : 1;
  return n;
}

std::size_t DiffRun::compared() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.compared ? 1 : 0;
  return n;
}

std::string jsonString(std::string_view text) {
  static const char* const hex = "0123456789abcdef";
  const std::string body = escapeUtf8(text, [](char c, std::string& out) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7F) {
      out += "\\u00";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  });
  std::string out;
  out.reserve(body.size() + 2);
  out += '"';
  out += body;
  out += '"';
  return out;
}

std::string xmlEscape(std::string_view text) {
  // XML 1.0 cannot hold control characters other than tab, LF and CR, not even as references.
  const std::string safe = escapeUtf8(text, [](char c, std::string& out) {
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r')
      appendReplacement(out);
    else
      out += c;
  });
  return htmlEscape(safe);  // & < > " ' as entities, valid in XML too
}

std::string diffJson(const DiffRun& run, const DiffOptions& o) {
  std::string s = "{\n  \"schema\": \"partsim-diff/1\",\n  \"mode\": \"" + run.mode +
                  "\",\n  \"a\": " + jsonString(o.a) + ",\n  \"b\": " + jsonString(o.b) +
                  ",\n  \"limits\": " + jsonLimits(o) + ",\n  \"frames\": [";
  bool first = true;
  for (const auto& r : run.frames) {
    if (o.failuresOnly && r.pass()) continue;
    s += (first ? "\n" : ",\n") + jsonFrame(r);
    first = false;
  }
  s += first ? "],\n" : "\n  ],\n";
  s += "  \"summary\": {\"frames\": " + std::to_string(run.frames.size()) +
       ", \"compared\": " + std::to_string(run.compared()) +
       ", \"failed\": " + std::to_string(run.failed()) +
       ", \"missing\": " + std::to_string(run.missing()) + ", \"worst\": " +
       jsonOr(run.worst != nullptr, run.worst ? jsonString(run.worst->name) : "") +
       ", \"result\": \"" + (run.failed() == 0 ? "pass" : "fail") +
       "\", \"sheet\": " + jsonOr(!run.sheet.empty(), jsonString(run.sheet)) + "}\n}\n";
  return s;
}

std::string diffJunit(const DiffRun& run, const DiffOptions& o) {
  const std::string n = std::to_string(run.frames.size()), f = std::to_string(run.failed());
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"partsim diff\" "
      "tests=\"" +
      n + "\" failures=\"" + f + "\" errors=\"0\">\n  <testsuite name=\"" +
      xmlEscape("partsim diff " + o.a + " " + o.b) + "\" tests=\"" + n + "\" failures=\"" + f +
      "\" errors=\"0\" skipped=\"0\">\n";
  for (const auto& r : run.frames) {
    s += "    <testcase classname=\"partsim.diff\" name=\"" + xmlEscape(r.name) + "\"";
    if (r.pass()) {
      s += "/>\n";
      continue;
    }
    s += ">\n      <failure type=\"" + xmlEscape(r.limitList()) + "\" message=\"" +
         xmlEscape(r.reasonText()) + "\">" + xmlEscape(metricsText(r)) +
         "</failure>\n    </testcase>\n";
  }
  return s + "  </testsuite>\n</testsuites>\n";
}

void checkJunitPath(const DiffOptions& o) {
  if (o.junit.empty()) return;
  const std::filesystem::path parent = std::filesystem::path(o.junit).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw InputError("--junit: folder " + quoteForMessage(parent.string()) + " does not exist");
}

void writeJunitFile(const DiffRun& run, const DiffOptions& o) {
  if (o.junit.empty()) return;
  const std::string xml = diffJunit(run, o);
  std::ofstream out(o.junit, std::ios::binary);
  out << xml;
  out.close();
  if (!out) throw RunError("--junit: cannot write " + quoteForMessage(o.junit));
}

}  // namespace partsim
