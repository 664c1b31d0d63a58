#include "common/dds_xml.h"

#include <gtest/gtest.h>

#include "common/dds.h"
#include "common/error.h"

namespace skysep::dds {
namespace {

const std::string kSection = "<Security><X/></Security>";

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

std::string ErrorOf(const std::string& xml) {
  try {
    (void)SecureDomainXml(xml, kSection, "test.xml");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

TEST(DdsXmlTest, TheBuiltInConfigGetsTheSectionInItsDomain) {
  const std::string out = SecureDomainXml(LoopbackConfigXml(), kSection, "loopback");
  EXPECT_EQ(Count(out, kSection), 1u);
  EXPECT_NE(out.find(kSection + "</Domain>"), std::string::npos);
}

// What fooled the substring test: "<Security" in a comment, and a second domain.
TEST(DdsXmlTest, CommentsDoNotCountAndEveryDomainIsSecured) {
  const std::string xml =
      "<CycloneDDS><!-- <Security> is added by skysep; --set it with care (Cyclone accepts --) -->"
      "<Domain id=\"0\"><General/></Domain><Domain id=\"7\"/><Domain id=\"8\"></Domain>"
      "</CycloneDDS>";
  const std::string out = SecureDomainXml(xml, kSection, "test.xml");
  EXPECT_EQ(Count(out, kSection), 3u) << out;
  EXPECT_NE(out.find("<General/>" + kSection + "</Domain>"), std::string::npos) << out;
  EXPECT_NE(out.find("<Domain id=\"8\">" + kSection + "</Domain>"), std::string::npos) << out;
}

TEST(DdsXmlTest, ConfigsThatCannotBeSecuredAreRefused) {
  EXPECT_NE(ErrorOf("<CycloneDDS>\n<Domain>\n<Security/></Domain></CycloneDDS>")
                .find("has its own <Security> element (line 3)"),
            std::string::npos);
  EXPECT_NE(ErrorOf("<CycloneDDS><Domain></CycloneDDS>").find("not well-formed XML at line 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf("<CycloneDDS><General/></CycloneDDS>").find("no <Domain> element"),
            std::string::npos);
  EXPECT_NE(ErrorOf("<Other><Domain/></Other>").find("root element is not <CycloneDDS>"),
            std::string::npos);
  EXPECT_NE(ErrorOf("<CycloneDDS><Domain/></CycloneDDS>junk").find("not well-formed"),
            std::string::npos);
  EXPECT_NE(ErrorOf("").find("test.xml"), std::string::npos);
}

}  // namespace
}  // namespace skysep::dds
