// The Markdown that rigcal's reports are written in, as HTML (for CALIB.report.html): headings,
// paragraphs, lists, tables, code blocks, `code` and **bold**. Not a general Markdown parser: what
// the reports use, with every character of the text escaped.
#pragma once

#include <string>

namespace rigcal {

std::string EscapeHtml(const std::string& text);
std::string MarkdownToHtml(const std::string& markdown);

}  // namespace rigcal
