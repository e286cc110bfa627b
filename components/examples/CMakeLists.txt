# The examples of docs/components.md ("Ports and endpoints"): a publisher, a subscriber with a
# handler, a REQ-REP service and its client. configs/ports-example.ini runs them; the docs
# quote this file (their excerpts are checked against it by the docs_examples test).
compage_add_component(examples SOURCES ports_example.cpp)
