#include "io/gallery_page.h"

#include <cctype>
#include <cstdio>

#include "io/atomic_file.h"

namespace partsim {

namespace {

const char* kStyle = R"css(
:root { color-scheme: dark; }
* { box-sizing: border-box; }
body { margin: 0; background: #16161a; color: #e6e6e6;
       font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; }
header, main { max-width: 1400px; margin: 0 auto; padding: 0 24px; }
header { padding-top: 24px; padding-bottom: 8px; border-bottom: 1px solid #333; }
h1 { margin: 0 0 4px; font-size: 28px; }
h2 { margin: 0 0 4px; font-size: 22px; color: #ffd27a; }
h3 { margin: 16px 0 4px; font-size: 15px; color: #aaa; }
a { color: #8cc8ff; }
nav ul { list-style: none; margin: 8px 0; padding: 0; display: flex; flex-wrap: wrap; gap: 6px 16px; }
#video-status { color: #9fd59f; }
#video-status.bad { color: #ff8a80; }
.scene { margin: 28px 0; padding: 20px; background: #202026; border-radius: 8px; }
.source { margin: 0; color: #999; font-size: 13px; }
.description { white-space: pre-line; margin: 10px 0; max-width: 900px; }
.media { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
figure { margin: 0; max-width: 100%; }
figcaption { color: #999; font-size: 13px; }
video, img { display: block; max-width: 100%; height: auto; background: #000; border-radius: 4px; }
video { width: 480px; }
pre { margin: 0; padding: 12px; overflow-x: auto; background: #111114; border-radius: 4px;
      font: 12px/1.4 ui-monospace, "DejaVu Sans Mono", monospace; color: #cfcfcf; }
.error { color: #ff8a80; white-space: pre-wrap; }
)css";

// Reports, on <body> and in #video-status, how many videos this browser can play.
const char* kScript = R"js(
(function () {
  var videos = Array.prototype.slice.call(document.querySelectorAll('video'));
  var body = document.body, status = document.getElementById('video-status');
  var ok = 0, decoded = 0, checked = 0, problems = [];
  function show() {
    body.setAttribute('data-videos', String(videos.length));
    body.setAttribute('data-videos-ok', String(ok));
    body.setAttribute('data-videos-decoded', String(decoded));
    body.setAttribute('data-videos-checked', String(checked));
    if (!status) return;
    if (checked < videos.length) { status.textContent = 'Checking videos\u2026'; return; }
    status.textContent = ok + ' of ' + videos.length + ' videos can play in this browser' +
        (problems.length ? ' (' + problems.join('; ') + ')' : '') + '.';
    status.className = ok === videos.length ? '' : 'bad';
  }
  videos.forEach(function (v) {
    var name = v.getAttribute('data-scene') || '?', settled = false;
    function settle(good, why) {
      if (settled) return;
      settled = true; checked++;
      if (good) ok++; else problems.push(name + ': ' + why);
      show();
    }
    v.addEventListener('loadeddata', function () { decoded++; show(); });
    if (!v.canPlayType('video/mp4; codecs="avc1.42E01E"')) {
      settle(false, 'this browser cannot play H.264 MP4');
      return;
    }
    function onMeta() { settle(v.videoWidth > 0, 'no picture in the video'); }
    if (v.readyState >= 1) onMeta(); else v.addEventListener('loadedmetadata', onMeta);
    var sources = v.querySelectorAll('source');
    if (sources.length) {
      sources[sources.length - 1].addEventListener('error', function () {
        settle(false, 'cannot load ' + this.getAttribute('src'));
      });
    }
    v.addEventListener('error', function () { settle(false, 'cannot decode'); });
    setTimeout(function () { settle(false, 'no metadata after 4 s'); }, 4000);
  });
  show();
})();
)js";

std::string anchorFor(std::size_t index, const std::string& name) {
  std::string id = "scene-" + std::to_string(index + 1) + "-";
  for (unsigned char c : name) id += std::isalnum(c) || c == '-' || c == '_' ? char(c) : '-';
  return id;
}

void append(std::string& out, const std::string& a) { out += a; }

}  // namespace

std::string htmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string urlPathEscape(const std::string& path) {
  std::string out;
  for (const unsigned char c : path) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

std::string galleryHtml(const std::vector<GallerySection>& sections, const std::string& title) {
  const auto attr = [](const std::string& url) { return htmlEscape(urlPathEscape(url)); };
  std::string h;
  append(h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
  append(h, "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
  append(h, "<meta name=\"generator\" content=\"partsim gallery\">\n");
  append(h, "<title>" + htmlEscape(title) + "</title>\n<style>" + kStyle + "</style>\n");
  append(h, "</head>\n<body>\n<header>\n<h1>" + htmlEscape(title) + "</h1>\n");
  std::size_t rendered = 0;
  for (const auto& s : sections) rendered += s.ok ? 1 : 0;
  append(h, "<p>" + std::to_string(sections.size()) + " scene" + (sections.size() == 1 ? "" : "s") +
                ", " + std::to_string(rendered) +
                " rendered by partsim. <span id=\"video-status\"></span></p>\n");
  append(h, "<nav>\n<ul>\n");
  for (std::size_t i = 0; i < sections.size(); ++i)
    append(h, "<li><a href=\"#" + anchorFor(i, sections[i].name) + "\">" +
                  htmlEscape(sections[i].title) + "</a></li>\n");
  append(h, "</ul>\n</nav>\n</header>\n<main>\n");

  for (std::size_t i = 0; i < sections.size(); ++i) {
    const GallerySection& s = sections[i];
    append(h, "<section class=\"scene\" id=\"" + anchorFor(i, s.name) + "\">\n");
    append(h, "<h2>" + htmlEscape(s.title) + "</h2>\n");
    std::string source = s.sourceFile;
    if (!s.details.empty()) source += (source.empty() ? "" : " \xC2\xB7 ") + s.details;
    if (!source.empty()) append(h, "<p class=\"source\">" + htmlEscape(source) + "</p>\n");
    if (!s.description.empty())
      append(h, "<p class=\"description\">" + htmlEscape(s.description) + "</p>\n");
    if (!s.ok) {
      append(h, "<p class=\"error\">Not rendered: " + htmlEscape(s.error) + "</p>\n");
    } else {
      append(h, "<div class=\"media\">\n<figure>\n");
      append(h, "<video controls muted playsinline preload=\"metadata\" data-scene=\"" +
                    htmlEscape(s.name) + "\"");
      if (s.width > 0 && s.height > 0)
        append(h, " width=\"" + std::to_string(s.width) + "\" height=\"" +
                      std::to_string(s.height) + "\"");
      if (!s.poster.empty()) append(h, " poster=\"" + attr(s.poster) + "\"");
      append(h, ">\n<source src=\"" + attr(s.video) + "\" type=\"video/mp4\">\n");
      append(h, "Your browser cannot play this video; <a href=\"" + attr(s.video) +
                    "\">download the MP4</a>.\n</video>\n");
      append(h, "<figcaption><a href=\"" + attr(s.video) + "\">" + htmlEscape(s.video) +
                    "</a> (H.264)</figcaption>\n</figure>\n");
      if (!s.sheet.empty()) {
        append(h, "<figure>\n<a href=\"" + attr(s.sheet) + "\"><img src=\"" + attr(s.sheet) +
                      "\" alt=\"Contact sheet of " + htmlEscape(s.title) +
                      ": evenly spaced frames\"></a>\n");
        append(h, "<figcaption>Contact sheet: evenly spaced frames</figcaption>\n</figure>\n");
      }
      append(h, "</div>\n<h3>Run summary</h3>\n<pre>" + htmlEscape(s.summary) + "</pre>\n");
    }
    append(h, "</section>\n");
  }
  append(h, "</main>\n<script>" + std::string(kScript) + "</script>\n</body>\n</html>\n");
  return h;
}

void writeTextFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = writeTempFile(path, text.data(), text.size());
  publishFile(tmp, path);
}

}  // namespace partsim
