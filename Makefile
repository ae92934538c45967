# hilrig build. Everything generated or built goes under build/.
#   make            build the processes and tools      make test    unit + integration tests
#   make demo       default rig end to end (lockstep)  make bench   timing against baselines
#   make demo RIG=probe|flexarm   tele-echography scan; the flexarm video with its gauges
#   make spy        lcm-spy with the rig types         make SAN=1   ASan+UBSan build
#   make install PREFIX=/usr/local DESTDIR=            make clean

PREFIX  ?= /usr/local
BUILD   := build
SAN     ?= 0
# Each set of flags links its programs and tests in a folder of its own (SAN=1: build/san), so
# `make SAN=1` never replaces the normal build's binaries; `make test` tests the one it built.
VARIANT := $(if $(filter 1,$(SAN)),$(BUILD)/san,$(BUILD))
BIN     := $(VARIANT)/bin
TESTBIN := $(VARIANT)/tests
GEN     := $(BUILD)/gen

# The build has no side effects: what a goal needs and this machine lacks is named, with the
# command that installs it. Only `make deps`, and `make test` / `make demo` (the README's two
# commands, through deps) run scripts/install-deps.sh, and those two only when something is missing.
BUILD_PKGS    := lcm yaml-0.1 cmocka eigen3 opencv4 libsodium
BUILD_MISSING := $(shell for p in $(BUILD_PKGS); do pkg-config --exists $$p 2>/dev/null || echo $$p; done; \
                   test -f /usr/include/cvode/cvode.h || echo cvode; command -v lcm-gen >/dev/null || echo lcm-gen)
DEPS_GOALS    := test demo
NO_DEPS_GOALS := deps clean
ifneq ($(filter $(DEPS_GOALS),$(MAKECMDGOALS)),)
  # what the tests and the demo run besides the build: the project's Python, the tools they call
  RUN_MISSING := $(shell $(CURDIR)/build/venv/bin/python -c 'import canopen, can, mcap' 2>/dev/null || echo build/venv; \
                   for c in ffmpeg tmux valgrind clang-format candump cyclictest javac Xvfb qemu-system-x86_64 busybox cpio; do \
                     command -v $$c >/dev/null || echo $$c; done; test -f /usr/share/java/jchart2d.jar || echo jchart2d; \
                   test -f $(CURDIR)/build/node/node_modules/@mcap/core/package.json || echo build/node)
endif
DEPS_MISSING := $(strip $(BUILD_MISSING) $(RUN_MISSING))
DEPS_INSTALL := make deps (runs scripts/install-deps.sh: apt-get, sudo when not root; pip for build/venv)
DRY_RUN      := $(findstring n,$(firstword -$(MAKEFLAGS)))
ifneq ($(DEPS_MISSING),)
  ifneq ($(HILRIG_DEPS_RAN),)
    $(error missing after scripts/install-deps.sh ran: $(DEPS_MISSING))
  endif
  ifneq ($(filter-out $(DEPS_GOALS) $(NO_DEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
    ifneq ($(BUILD_MISSING),)
      $(error missing: $(BUILD_MISSING); install with: $(DEPS_INSTALL))
    endif
  endif
  ifneq ($(filter $(DEPS_GOALS),$(MAKECMDGOALS)),)
    $(info make: missing $(DEPS_MISSING); $(firstword $(filter $(DEPS_GOALS),$(MAKECMDGOALS))) \
      installs them first: $(DEPS_INSTALL))
  endif
  # A goal that waits for deps is made by a new make: pkg-config's flags, read when this one
  # parsed, are empty until the libraries are installed. Under -n it is printed, not run.
  AFTER_DEPS = $(if $(DRY_RUN),,+)$(MAKE) --no-print-directory $@ HILRIG_DEPS_RAN=1
endif

CC      ?= cc
CXX     ?= c++
CFLAGS  ?= -O2 -g
CXXFLAGS ?= -O2 -g
CXXFLAGS += -std=c++17 -Wall -Wextra -Wno-unused-parameter -MMD -MP -Ilib -I$(GEN)/c -I/usr/include/eigen3
CFLAGS  += -std=c11 -D_GNU_SOURCE -Wall -Wextra -Wno-unused-parameter -MMD -MP
CFLAGS  += -Ilib -I$(GEN)/c $(shell pkg-config --cflags lcm yaml-0.1 libsodium 2>/dev/null)
LDLIBS  += $(shell pkg-config --libs lcm yaml-0.1 libsodium 2>/dev/null) -lsundials_cvode -lsundials_nvecserial -lstdc++ -lm -lpthread
ifeq ($(SAN),1)
  CFLAGS  += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
  CXXFLAGS += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
  LDFLAGS += -fsanitize=address,undefined
endif

# Objects live in a folder per set of flags, so SAN=1 and back never mixes them (nor races
# with another make using other flags); the stamp relinks the programs when the flags change.
FLAGS_HASH  := $(shell echo '$(CC) $(CFLAGS) $(CXXFLAGS) $(LDFLAGS)' | md5sum | cut -c1-8)
OBJ         := $(BUILD)/obj/$(FLAGS_HASH)
FLAGS_STAMP := $(VARIANT)/flags.$(FLAGS_HASH)

LCMTYPES := $(wildcard lcmtypes/*.lcm)
GEN_C    := $(patsubst lcmtypes/%.lcm,$(GEN)/c/rig_%.c,$(LCMTYPES))
# lib/ in layers, each a folder (core, sim, sim/models, canopen, rig, laws): tests/integration/layers.sh, scripts/check-layers.py
LIB_SRC  := $(wildcard lib/*/*.c lib/*/*/*.c)
LIB_CXX  := $(wildcard lib/*/*.cc lib/*/*/*.cc)     # C++ (Eigen) behind C headers
LIB_OBJ  := $(patsubst %.c,$(OBJ)/%.o,$(LIB_SRC)) $(patsubst %.cc,$(OBJ)/%.o,$(LIB_CXX)) \
            $(patsubst $(GEN)/c/%.c,$(OBJ)/gen/%.o,$(GEN_C))
LIBA     := $(BUILD)/lib/$(FLAGS_HASH)/libhilrig.a

PROGRAMS := $(BIN)/rig-plant $(BIN)/rig-controller $(BIN)/rig-teleop
# a tool of several files: tools/NAME/ with C or C++ sources (tools/plot/ and tools/export/ are Python)
TOOL_DIRS := $(sort $(patsubst tools/%/,%,$(dir $(wildcard tools/*/*.c tools/*/*.cc))))
TOOLS    := $(patsubst tools/%.c,$(BIN)/rig-%,$(wildcard tools/*.c)) $(patsubst %,$(BIN)/rig-%,$(TOOL_DIRS))
# Python tools run from build/bin (a link to the source: the script finds build/gen/python and
# build/venv from where it really is); installed as copies, beside the types in share/hilrig
PY_TOOLS := $(BIN)/rig-export
TESTS    := $(patsubst tests/unit/%.c,$(TESTBIN)/%,$(wildcard tests/unit/test_*.c))

.PHONY: all deps test demo bench spy install clean
# keep objects made through the pattern rule (tools, tests): make would delete them as intermediate
.PRECIOUS: $(OBJ)/%.o
all: $(PROGRAMS) $(TOOLS) $(PY_TOOLS) $(GEN)/python/.stamp $(GEN)/java/.stamp

$(FLAGS_STAMP):
	@mkdir -p $(VARIANT) && rm -f $(VARIANT)/flags.* && touch $@

# --- the LCM contract -------------------------------------------------------------------------
$(GEN)/c/.stamp: $(LCMTYPES)
	@mkdir -p $(GEN)/c
	lcm-gen -c --c-cpath $(GEN)/c --c-hpath $(GEN)/c $(LCMTYPES)
	@touch $@
# the empty recipe makes make look at the generated files again once the stamp has run (without
# it, the first make after a change of an .lcm file linked objects of the old ones)
$(GEN_C): $(GEN)/c/.stamp ;
$(GEN)/python/.stamp: $(LCMTYPES)
	@mkdir -p $(GEN)/python
	lcm-gen -p --ppath $(GEN)/python $(LCMTYPES)
	@touch $@
$(GEN)/java/.stamp: $(LCMTYPES)
	@mkdir -p $(GEN)/java
	lcm-gen -j --jpath $(GEN)/java $(LCMTYPES)
	@touch $@
LCM_JAR := $(firstword $(wildcard /usr/share/java/lcm.jar /usr/local/share/java/lcm.jar))
$(BUILD)/rig_types.jar: $(GEN)/java/.stamp
	@command -v javac >/dev/null || { echo "make spy: javac not found; run scripts/install-deps.sh" >&2; exit 1; }
	@mkdir -p $(BUILD)/java-classes
	javac -nowarn -cp $(LCM_JAR) -d $(BUILD)/java-classes $$(find $(GEN)/java -name '*.java')
	jar cf $@ -C $(BUILD)/java-classes .

# --- library, processes, tools ----------------------------------------------------------------
$(OBJ)/gen/%.o: $(GEN)/c/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Wno-extra -c $< -o $@
$(OBJ)/%.o: %.c $(GEN)/c/.stamp
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -c $< -o $@
$(OBJ)/%.o: %.cc $(GEN)/c/.stamp
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -c $< -o $@
$(LIBA): $(LIB_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

define program
$(BIN)/$(1): $(patsubst %.c,$(OBJ)/%.o,$(wildcard $(2)/*.c)) $(LIBA) $(FLAGS_STAMP)
	@mkdir -p $$(@D)
	$$(CC) $$(LDFLAGS) $$(filter %.o %.a,$$^) $$(LDLIBS) -o $$@
endef
$(eval $(call program,rig-plant,plant))
$(eval $(call program,rig-controller,controller))
$(eval $(call program,rig-teleop,teleop))
$(BIN)/rig-%: $(OBJ)/tools/%.o $(LIBA) $(FLAGS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(filter %.o %.a,$^) $(LDLIBS) -o $@

# A tool in a folder links its C and C++ files as rig-NAME; C++ there means OpenCV (the video tools).
OPENCV_CFLAGS := $(shell pkg-config --cflags opencv4 2>/dev/null)
OPENCV_LIBS   := $(shell pkg-config --libs opencv4 2>/dev/null)
$(OBJ)/tools/%.o: CXXFLAGS += $(OPENCV_CFLAGS) -Itools
define tool_dir
$(BIN)/rig-$(1): $(patsubst %.c,$(OBJ)/%.o,$(wildcard tools/$(1)/*.c)) $(patsubst %.cc,$(OBJ)/%.o,$(wildcard tools/$(1)/*.cc)) $(LIBA) $(FLAGS_STAMP)
	@mkdir -p $$(@D)
	$$(CXX) $$(LDFLAGS) $$(filter %.o,$$^) $$(filter %.a,$$^) $(if $(wildcard tools/$(1)/*.cc),$$(OPENCV_LIBS)) $$(LDLIBS) -o $$@
endef
$(foreach t,$(TOOL_DIRS),$(eval $(call tool_dir,$(t))))
$(BIN)/rig-export: tools/export/rig-export.py
	@mkdir -p $(@D)
	ln -sf $(CURDIR)/$< $@
# `make rig-NAME`: one program or tool, in this flag set's bin folder
.PHONY: $(notdir $(PROGRAMS) $(TOOLS) $(PY_TOOLS))
$(notdir $(PROGRAMS) $(TOOLS) $(PY_TOOLS)): %: $(BIN)/%

# Unit tests link the process modules they test (everything but main.c, which holds only the
# command line, the subscriptions and the wait loop) as well as lib/; they
# name a process header by its folder (controller/modes.h).
$(OBJ)/tests/%.o: CFLAGS += -I.
APP_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(filter-out %/main.c,$(wildcard plant/*.c controller/*.c teleop/*.c)))
# the allocation counter wraps the allocator
$(TESTBIN)/test_noalloc: LDFLAGS += -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc
$(TESTBIN)/%: $(OBJ)/tests/unit/%.o $(APP_OBJ) $(LIBA) $(FLAGS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(filter %.o %.a,$^) $(shell pkg-config --libs cmocka) $(LDLIBS) -o $@

# --- what users run ---------------------------------------------------------------------------
deps:
	bash scripts/install-deps.sh

test: $(if $(DEPS_MISSING),deps,all $(TESTS) $(BUILD)/rig_types.jar)   # the jar: lcm-spy's test (spy_plot.sh)
	$(or $(AFTER_DEPS),@HILRIG_BUILD=$(abspath $(VARIANT)) HILRIG_BIN=$(abspath $(BIN)) bash tests/run.sh)

demo: $(if $(DEPS_MISSING),deps,all)
	$(or $(AFTER_DEPS),@RIG=$(RIG) HILRIG_BIN=$(abspath $(BIN)) bash scripts/demo.sh)

bench: all
	@HILRIG_BIN=$(abspath $(BIN)) bash scripts/bench.sh

spy: all $(BUILD)/rig_types.jar
	@bash scripts/spy.sh

install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/hilrig/config $(DESTDIR)$(PREFIX)/share/hilrig/lcmtypes
	install -m 755 $(PROGRAMS) $(TOOLS) $(DESTDIR)$(PREFIX)/bin/
	install -m 755 scripts/launch.sh $(DESTDIR)$(PREFIX)/bin/rig-launch
	install -m 644 scripts/rig-lib.sh $(DESTDIR)$(PREFIX)/share/hilrig/
	install -m 755 tools/plot/rig-plot.py $(DESTDIR)$(PREFIX)/bin/rig-plot
	install -m 755 tools/export/rig-export.py $(DESTDIR)$(PREFIX)/bin/rig-export
	install -d $(DESTDIR)$(PREFIX)/share/hilrig/python/rig
	install -m 644 $(GEN)/python/rig/*.py $(DESTDIR)$(PREFIX)/share/hilrig/python/rig/
	install -m 644 config/*.yaml config/*.csv $(DESTDIR)$(PREFIX)/share/hilrig/config/
	install -d $(DESTDIR)$(PREFIX)/share/hilrig/config/eds
	install -m 644 config/eds/*.eds $(DESTDIR)$(PREFIX)/share/hilrig/config/eds/
	install -m 644 $(LCMTYPES) $(DESTDIR)$(PREFIX)/share/hilrig/lcmtypes/

clean:
	rm -rf $(BUILD)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
