# bumpsim: Snakemake reproduction of every experiment of Wang et al., "Modelling particle kinetic
# behaviour considering asperity contact", Granular Matter 21(2), 2019 (SPEC §6).
#
#   snakemake -j2                                  # everything switched on in config/config.yaml
#   snakemake -j2 --configfile config/ci.yaml      # the small CI configuration
#   snakemake -j2 mixed                            # one experiment group
#   snakemake --report results/report.html         # figures and the paper table as HTML
#
# Rules call the bumpsim CLI; the physics lives in the package. docs/workflow.md explains it.
import os

from snakemake.utils import min_version

min_version("9.0")


configfile: os.path.join(workflow.basedir, "config/config.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


# the gather_<group> jobs are local too (localrule: True in simulate.smk): reading files and
# drawing, no simulation
localrules:
    all,
    compare,
    benchmarks,


rule all:
    input:
        all_targets(),


include: "workflow/rules/simulate.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/damping.smk"
include: "workflow/rules/energy_loss.smk"
include: "workflow/rules/energy_budget.smk"
include: "workflow/rules/gap_sweep.smk"
include: "workflow/rules/mixed.smk"
include: "workflow/rules/conventions.smk"
include: "workflow/rules/clumps.smk"
include: "workflow/rules/incline.smk"
include: "workflow/rules/friction.smk"
