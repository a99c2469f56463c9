// The labelling page (web/label.html, label.js, label.css), compiled into the program by
// embed_page.cmake so that the binary alone serves it: no files to install, no build step for
// the page itself.
#pragma once

namespace prefmarl::cli {

extern const char kLabelPageHtml[];
extern const char kLabelPageScript[];
extern const char kLabelPageStyle[];

}  // namespace prefmarl::cli
