// Prints the settings reference (docs/SETTINGS.md) generated from the declarations:
//   build/common/retarget_settings_reference > docs/SETTINGS.md
#include "retarget/common/declared_settings.hpp"

#include <iostream>

int main() {
  std::cout << retarget::config::SettingsReference();
  return 0;
}
