// The reports' Markdown as HTML: each construct the reports use, and escaping.
#include "io/markdown_html.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

TEST(MarkdownHtml, HeadingsTablesListsCodeAndEscaping) {
  const std::string md =
      "# rigcal joint <calibration>\n"
      "\n"
      "Text with `a|b` and **bold** & more\n"
      "on two lines.\n"
      "\n"
      "| camera | fx [px] |\n"
      "|---|---|\n"
      "| left | 521.3 |\n"
      "| `ir` | 577.1 |\n"
      "\n"
      "- first item\n"
      "  continued\n"
      "- second\n"
      "\n"
      "```\n"
      "x < y\n"
      "```\n"
      "## Notes\n";
  const std::string h = MarkdownToHtml(md);
  EXPECT_NE(h.find("<h1>rigcal joint &lt;calibration&gt;</h1>"), std::string::npos) << h;
  EXPECT_NE(h.find("<p>Text with <code>a|b</code> and <b>bold</b> &amp; more on two lines.</p>"), std::string::npos) << h;
  EXPECT_NE(h.find("<tr><th>camera</th><th>fx [px]</th></tr>"), std::string::npos) << h;
  EXPECT_NE(h.find("<tr><td>left</td><td>521.3</td></tr>"), std::string::npos) << h;
  EXPECT_NE(h.find("<tr><td><code>ir</code></td><td>577.1</td></tr>"), std::string::npos) << h;
  EXPECT_EQ(h.find("---"), std::string::npos) << "the separator row is not a row";
  EXPECT_NE(h.find("<li>first item continued</li>"), std::string::npos) << h;
  EXPECT_NE(h.find("<li>second</li>"), std::string::npos) << h;
  EXPECT_NE(h.find("<pre>x &lt; y\n</pre>"), std::string::npos) << h;
  EXPECT_NE(h.find("<h2>Notes</h2>"), std::string::npos) << h;
  EXPECT_EQ(h.find("<calibration>"), std::string::npos) << "unescaped";
}

}  // namespace
}  // namespace rigcal
