// The trade studies' tables (the seed's Tables 1-5 and 1-6); the studies themselves run through
// the command line in tests/control/static_soar_test.cpp (StaticSoarCli).

#include "updraft/studies/trade_study.hpp"

#include <gtest/gtest.h>

namespace updraft::studies {
namespace {

TEST(TradeStudy, TablesHaveTheSeedLayout) {
  EXPECT_EQ(seed_bank_trade().size(), 26u);
  EXPECT_EQ(seed_mass_trade().size(), 7u);
  EXPECT_DOUBLE_EQ(seed_bank_trade()[2].seed_climb_mps, 0.37809);
  EXPECT_DOUBLE_EQ(seed_mass_trade()[5].wing_area_m2, 0.5055);
}

}  // namespace
}  // namespace updraft::studies
