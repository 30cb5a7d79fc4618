list(APPEND MARGINAL_APP_SOURCES
  app/main.cpp
  app/Cli.cpp
  app/cmd_pack.cpp
  app/cmd_info.cpp
  app/cmd_linear.cpp
  app/cmd_modes.cpp
  app/cmd_rheology.cpp)
