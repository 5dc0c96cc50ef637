# Workflows the CLI and the studio share (COLMAP's controller pattern): each runs library stages
# across module boundaries that the stages themselves must not cross (prep never sees the catalog).
facecap_add_library(facecap_workflows
  SOURCES
    prep_workflow.cpp
  DEPS facecap_acquisition facecap_prep facecap_training)
