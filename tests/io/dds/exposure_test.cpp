// How exposed a DDS configuration is (io/dds/exposure.h), read as Cyclone reads it, without
// creating a participant: the tests stay on loopback.
#include "ehlc/io/dds/exposure.h"

#include <gtest/gtest.h>

#include <string>

namespace ehlc::io::dds {
namespace {

const std::string kLoopbackFile = std::string("file://") + EHLC_SOURCE_DIR + "/io/dds/loopback.xml";

TEST(DdsExposure, TheCompiledInDefaultAndTheShippedLoopbackFileAreConfinedAndGiveNoWarning) {
  const Exposure unset = exposure_of("", false);
  EXPECT_TRUE(unset.loopback);
  EXPECT_EQ(exposure_warning(unset), "");
  const Exposure file = exposure_of(kLoopbackFile, false);
  EXPECT_TRUE(file.loopback) << file.unreadable;
  ASSERT_EQ(file.interfaces.size(), 1U);
  EXPECT_EQ(file.interfaces[0], "lo");
  EXPECT_FALSE(file.secured);
  EXPECT_EQ(exposure_warning(file), "");
}

TEST(DdsExposure, AnotherInterfaceUnsecuredIsWarnedOfWithTheFix) {
  const Exposure e = exposure_of(
      "<General><Interfaces><NetworkInterface name=\"eth0\" priority=\"default\"/></Interfaces></General>", false);
  EXPECT_FALSE(e.loopback);
  const std::string w = exposure_warning(e);
  EXPECT_NE(w.find("DDS Security is off and the domain is not confined to loopback (CYCLONEDDS_URI names the "
                   "interface eth0)"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("EHLC_DDS_SECURITY=DIR"), std::string::npos) << w;
  // The older form, an address, and the loopback file followed by a fragment that adds eth0.
  EXPECT_FALSE(
      exposure_of("<General><NetworkInterfaceAddress>192.168.1.5</NetworkInterfaceAddress></General>", false).loopback);
  const Exposure both = exposure_of(
      kLoopbackFile + ",<General><Interfaces><NetworkInterface address=\"10.0.0.2\"/></Interfaces></General>", false);
  EXPECT_FALSE(both.loopback);
  EXPECT_EQ(both.interfaces.size(), 2U);
  EXPECT_TRUE(
      exposure_of("<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces></General>", false)
          .loopback);
}

TEST(DdsExposure, AConfigurationThatNamesNoInterfaceLetsCyclonePickOneAndIsWarnedOf) {
  const Exposure e = exposure_of("<Tracing><Verbosity>fine</Verbosity></Tracing>", false);
  EXPECT_FALSE(e.loopback);
  EXPECT_NE(exposure_warning(e).find("names no interface, so Cyclone picks one"), std::string::npos);
  EXPECT_FALSE(
      exposure_of("<General><Interfaces><NetworkInterface autodetermine=\"true\"/></Interfaces></General>", false)
          .loopback);
}

TEST(DdsExposure, SecuredIsNotWarnedOfOnAnyInterface) {
  const std::string eth0 = "<General><Interfaces><NetworkInterface name=\"eth0\"/></Interfaces></General>";
  EXPECT_EQ(exposure_warning(exposure_of(eth0, true)), "");  // EHLC_DDS_SECURITY
  const Exposure section = exposure_of(eth0 + ",<Domain Id=\"any\"><Security></Security></Domain>", false);
  EXPECT_TRUE(section.secured);
  EXPECT_EQ(exposure_warning(section), "");
}

// Cyclone matches names without regard to case, reads fragments with `</>` closes, and applies a
// <Domain Id> section to that domain alone: so does the check.
TEST(DdsExposure, NamesAreReadAsCycloneReadsThemAndAnotherDomainsSectionIsNotRead) {
  const Exposure upper = exposure_of(
      "<General><Interfaces><NetworkInterface name=\"lo\"/><networkinterface Name=\"eth0\"/></Interfaces></General>",
      false);
  EXPECT_FALSE(upper.loopback);
  EXPECT_EQ(upper.interfaces.size(), 2U);
  EXPECT_FALSE(exposure_of("<General><Interfaces><NetworkInterface AutoDetermine=\"TRUE\"/></></>", false).loopback);
  EXPECT_TRUE(exposure_of("<General><Interfaces><NetworkInterface name=\"lo\"/></></>", false).loopback);
  const std::string eth0 = "<General><Interfaces><NetworkInterface name=\"eth0\"/></Interfaces></General>";
  const std::string secured_7 = ",<Domain Id=\"7\"><Security></Security></Domain>";
  EXPECT_FALSE(exposure_of(eth0 + secured_7, false, 3).secured);  // domain 7's section: not ours
  EXPECT_TRUE(exposure_of(eth0 + secured_7, false, 7).secured);
  EXPECT_TRUE(
      exposure_of("<Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces></General>"
                  "</Domain>,<Domain Id=\"9\"><General><Interfaces><NetworkInterface name=\"eth0\"/></Interfaces>"
                  "</General></Domain>",
                  false, 3)
          .loopback);
}

TEST(DdsExposure, AnUnreadableConfigurationIsNotTakenForLoopback) {
  const Exposure missing = exposure_of("file:///no/such/cyclonedds.xml", false);
  EXPECT_FALSE(missing.loopback);
  EXPECT_NE(exposure_warning(missing).find("could not be read (/no/such/cyclonedds.xml: cannot be read)"),
            std::string::npos)
      << exposure_warning(missing);
  EXPECT_FALSE(exposure_of("<General><Interfaces>", false).loopback);
}

}  // namespace
}  // namespace ehlc::io::dds
