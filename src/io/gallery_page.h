// gallery_page.h — the self-contained HTML page `partsim gallery` writes (output/index.html):
// one section per scene with its title, description, the MP4 in a <video>, the contact
// sheet and the run summary. Inline CSS, no external resources, links relative to the page.
// A small inline script checks, in the browser that opens the page, that every video can
// play: it sets on <body>
//   data-videos          the number of <video> elements
//   data-videos-ok       how many report canPlayType('video/mp4; codecs="avc1.42E01E"') and
//                        loaded their metadata (a decoded width > 0)
//   data-videos-decoded  how many decoded a first frame (readyState >= 2)
//   data-videos-checked  how many have settled (ok, failed or timed out after 4 s)
// and shows the result in the page header (tests read them with `chromium --dump-dom`).
#pragma once

#include <string>
#include <vector>

namespace partsim {

struct GallerySection {
  std::string name;           // scene name (its folder beside the page)
  std::string title;          // heading
  std::string sourceFile;     // the scene file, as given
  std::string description;    // plain text; line breaks are kept
  std::string details;        // one line: frames, size, fps, integrator
  bool ok = false;            // rendered: video, sheet and summary below are valid
  std::string video;          // page-relative paths, not yet URL-encoded ("fountain/fountain.mp4")
  std::string poster;         // "" = none
  std::string sheet;          // "" = none
  int width = 0, height = 0;  // of the video
  std::string summary;        // the run summary (plain text)
  std::string error;          // why it was not rendered (when !ok)
};

// &, <, >, " and ' as character references.
std::string htmlEscape(const std::string& text);

// Percent-encodes every byte of a relative URL path except unreserved characters
// (A-Z a-z 0-9 - . _ ~) and '/'.
std::string urlPathEscape(const std::string& path);

// The whole page.
std::string galleryHtml(const std::vector<GallerySection>& sections, const std::string& title);

// Writes `text` under a temporary name beside `path` and renames it over `path`.
// Throws RunError naming `path`; leaves nothing behind on failure.
void writeTextFileAtomic(const std::string& path, const std::string& text);

}  // namespace partsim
