//! The shaders as text and as pipelines: each shader is one WGSL text for every arm size and
//! both precisions ([`ShaderText::source`] swaps its `const N` line and its `alias real` line),
//! made of [`COMMON`] (`shaders/common.wgsl`, what both need) and its own file, and one pipeline
//! per job shape ([`PipelineShape`]: the shader's `override` constants), compiled on first use
//! and kept (`Pipelines`).

use super::super::{Job, Kind, Needs, Precision, kind_index};
use super::context::scoped;
use super::layout::{ChainTables, joint_axes};
use crate::error::Result;
use crate::model::JointKind;
use crate::model::planar::MAX_LINKS;
use crate::slice::MAX_AXES;

/// What both shaders need, written once: `shaders/common.wgsl`, put before each shader's own
/// text (the job's integer constants, the tile, the output slots, `emit`, `divide`, `dot`,
/// `axpy`, `cholesky`, `solve`, and the `alias real` line).
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");

/// The planar shader's text, [`COMMON`] then `shaders/planar.wgsl`: the f32 variant
/// (`alias real = f32;`) for arms of 4 links (`const N: u32 = 4u;`).
pub const SHADER: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/planar.wgsl")
);

/// The one line of [`SHADER`] that sets the number of links.
pub const LINKS_LINE: &str = "const N: u32 = 4u;";

/// The one line of every shader's text that names the float type.
pub const REAL_ALIAS_F32: &str = "alias real = f32;";

/// Its replacement in the f64 variant.
pub const REAL_ALIAS_F64: &str = "alias real = f64;";

/// One shader: its text and the line of it that says the number of links (or joints). Besides
/// that line and [`REAL_ALIAS_F32`] nothing in the text varies; every loop of it runs over a
/// range fixed by a constant or an override and changes its counter only in its update step
/// (what `Pipelines` relies on to compile it without wgpu's loop bounding).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShaderText {
    /// Where it lives, for messages (`shaders/planar.wgsl`).
    pub label: &'static str,
    /// The text: [`COMMON`], then the shader's own file.
    pub text: &'static str,
    /// Its `const N: u32 = …u;` line.
    pub links_line: &'static str,
}

/// The planar shader, `shaders/planar.wgsl`.
pub const PLANAR: ShaderText = ShaderText {
    label: "shaders/planar.wgsl",
    text: SHADER,
    links_line: LINKS_LINE,
};

impl ShaderText {
    /// The text for `n` links in a precision: the links line says `n`, for f64 the `alias real`
    /// line is swapped, and every loop with a constant bound is unrolled ([`super::unroll`]).
    pub fn source(&self, precision: Precision, n: usize) -> String {
        let source = self
            .text
            .replacen(self.links_line, &format!("const N: u32 = {n}u;"), 1);
        let source = match precision {
            Precision::F32 => source,
            Precision::F64 => source.replacen(REAL_ALIAS_F32, REAL_ALIAS_F64, 1),
        };
        super::unroll::unroll(&source)
    }
}

/// The spatial shader's text, [`COMMON`], `shaders/spatial.wgsl` and its singular values,
/// `shaders/singular.wgsl`: the f32 variant for chains of 7 joints (`const N: u32 = 7u;`).
pub const CHAIN_SHADER: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/spatial.wgsl"),
    include_str!("../../../shaders/singular.wgsl")
);

/// The one line of [`CHAIN_SHADER`] that sets the number of joints.
pub const CHAIN_JOINTS_LINE: &str = "const N: u32 = 7u;";

/// The spatial shader, `shaders/spatial.wgsl`.
pub const CHAIN: ShaderText = ShaderText {
    label: "shaders/spatial.wgsl",
    text: CHAIN_SHADER,
    links_line: CHAIN_JOINTS_LINE,
};

/// The planar shader's text for arms of `n` links in a precision ([`ShaderText::source`]).
pub fn shader_source(precision: Precision, n: usize) -> String {
    PLANAR.source(precision, n)
}

/// What one pipeline of a shader is specialised for: the value of its `const N` (one module
/// per value) and of its `override` constants. With them fixed every loop of the shader has a
/// constant trip count, every branch but the stores is decided when the pipeline is compiled,
/// and what is not requested is not computed.
pub trait PipelineShape: Copy + PartialEq + std::fmt::Debug {
    /// The shader.
    const SHADER: ShaderText;
    /// The value of its `const N`.
    fn links(&self) -> usize;
    /// The values of its `override` constants, by name.
    fn constants(&self) -> Vec<(String, f64)>;
}

/// A planar job's [`PipelineShape`]: the arm's number of links and, as the shader's `override`
/// constants, the number of slice axes, the job's [`Needs`] (requested quantities included) and
/// which link angles vary along which axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Links of the arm.
    pub n: usize,
    /// Axes of the slice.
    pub axes: usize,
    /// Which links need which intermediate results, and what is requested.
    pub needs: Needs,
    /// Bit a · MAX_LINKS + i − 1 set where the angle of link i varies along axis a (its entries
    /// in the trig tables along other axes are constant and need no loading per configuration).
    pub depends: u32,
}

impl Shape {
    /// The shape of a job.
    pub fn of(job: &Job) -> Shape {
        let mut depends = 0;
        for (i, (_, gain)) in super::super::link_angles(&job.slice).iter().enumerate() {
            for a in 0..job.slice.axes.len() {
                if gain[a] != 0.0 {
                    depends |= 1 << (a * MAX_LINKS + i);
                }
            }
        }
        Shape {
            n: job.model.n(),
            axes: job.slice.axes.len(),
            needs: job.needs,
            depends,
        }
    }
}

/// The `override` constants every shader has for a job's [`Needs`]: `NEEDS_*` and
/// `REQUESTED_<KIND>`.
pub fn needs_constants(needs: &Needs) -> Vec<(String, f64)> {
    let mut constants = vec![
        ("NEEDS_Y_DYN".to_string(), needs.y_dyn.into()),
        ("NEEDS_Y_KIN".to_string(), needs.y_kin.into()),
        ("NEEDS_MANIP".to_string(), needs.manip.into()),
        ("NEEDS_DYNMANIP".to_string(), needs.dynmanip.into()),
    ];
    for kind in Kind::ALL {
        constants.push((
            format!("REQUESTED_{}", kind.name().to_uppercase()),
            needs.requested[kind_index(kind)].into(),
        ));
    }
    constants
}

impl PipelineShape for Shape {
    const SHADER: ShaderText = PLANAR;

    fn links(&self) -> usize {
        self.n
    }

    fn constants(&self) -> Vec<(String, f64)> {
        let mut constants = vec![
            ("AXES".to_string(), self.axes as f64),
            ("DEPENDS".to_string(), self.depends.into()),
        ];
        constants.extend(needs_constants(&self.needs));
        constants
    }
}

/// A spatial job's [`PipelineShape`] (`shaders/spatial.wgsl`): the chain's number of joints and,
/// as the shader's `override` constants, the task, the joint kinds, the generic ranks, the
/// job's [`Needs`], which joint varies along which axis and which limits the shader tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainShape {
    /// Joints of the chain.
    pub n: usize,
    /// Axes of the slice.
    pub axes: usize,
    /// Rows of the hand's task Jacobian (3 or 6).
    pub rows: u32,
    /// The task's generic rank.
    pub task_rank: u32,
    /// Bit i: joint i is prismatic.
    pub prismatic: u32,
    /// Generic ranks of Λⱼ, Λᵏⱼ, Jⱼ and Jⱼ M⁻¹, two bits per link ([`pack_ranks`]).
    pub ranks: [u32; 4],
    /// Which links need which intermediate results, and what is requested.
    pub needs: Needs,
    /// Per axis, bit i: joint i's position varies along it.
    pub depends: [u32; MAX_AXES],
    /// Bit i: the shader tests joint i's limits ([`ChainTables::tested_in_shader`]).
    pub limited: u32,
    /// Which rows of a pose task the hand's own indices take (`HandAxes::code`).
    pub hand_axes: u32,
}

/// Ranks by link − 1 as two bits each, capped at 3 (a link's Jacobian has three rows; the
/// hand's own entry is read only for a position task).
pub fn pack_ranks(ranks: &[usize]) -> u32 {
    ranks
        .iter()
        .enumerate()
        .fold(0, |bits, (jj, &r)| bits | (r.min(3) as u32) << (2 * jj))
}

impl ChainShape {
    /// The shape of a spatial job, whose tables are `tables`.
    pub fn of(job: &Job, tables: &ChainTables) -> ChainShape {
        let model = &job.model;
        let ranks = model.ranks().for_axes(job.opts.hand_axes);
        let mut depends = [0; MAX_AXES];
        for i in 0..model.n() {
            let axes = joint_axes(job, i);
            for (a, bits) in depends.iter_mut().enumerate() {
                *bits |= (axes >> a & 1) << i;
            }
        }
        ChainShape {
            n: model.n(),
            axes: job.slice.axes.len(),
            rows: model.task.rows() as u32,
            task_rank: ranks.task as u32,
            prismatic: model
                .joints
                .iter()
                .enumerate()
                .filter(|(_, j)| j.kind == JointKind::Prismatic)
                .fold(0, |bits, (i, _)| bits | 1 << i),
            ranks: [
                pack_ranks(&ranks.drmm),
                pack_ranks(&ranks.rmm),
                pack_ranks(&ranks.manip),
                pack_ranks(&ranks.dynmanip),
            ],
            needs: job.needs,
            depends,
            limited: tables.tested_in_shader,
            hand_axes: job.opts.hand_axes.code(),
        }
    }
}

impl PipelineShape for ChainShape {
    const SHADER: ShaderText = CHAIN;

    fn links(&self) -> usize {
        self.n
    }

    fn constants(&self) -> Vec<(String, f64)> {
        let [drmm, rmm, manip, dynmanip] = self.ranks;
        let mut constants = vec![
            ("AXES".to_string(), self.axes as f64),
            ("ROWS".to_string(), self.rows.into()),
            ("TASK_RANK".to_string(), self.task_rank.into()),
            ("PRISMATIC".to_string(), self.prismatic.into()),
            ("RANK_DRMM".to_string(), drmm.into()),
            ("RANK_RMM".to_string(), rmm.into()),
            ("RANK_MANIP".to_string(), manip.into()),
            ("RANK_DYNMANIP".to_string(), dynmanip.into()),
            ("LIMITED".to_string(), self.limited.into()),
            ("HAND_AXES".to_string(), self.hand_axes.into()),
        ];
        for (a, bits) in self.depends.iter().enumerate() {
            constants.push((format!("DEPENDS_{a}"), (*bits).into()));
        }
        constants.extend(needs_constants(&self.needs));
        constants
    }
}

/// The modules (one per `const N`) and pipelines (one per shape) of one shader in one
/// precision, made on first use.
#[derive(Debug)]
pub(super) struct Pipelines<S> {
    modules: Vec<(usize, wgpu::ShaderModule)>,
    pipelines: Vec<(S, wgpu::ComputePipeline)>,
}

impl<S> Default for Pipelines<S> {
    fn default() -> Self {
        Pipelines {
            modules: Vec::new(),
            pipelines: Vec::new(),
        }
    }
}

impl<S: PipelineShape> Pipelines<S> {
    /// The pipeline for jobs of `shape`; compile errors are [`crate::Error::Device`].
    pub(super) fn get(
        &mut self,
        device: &wgpu::Device,
        precision: Precision,
        shape: S,
    ) -> Result<wgpu::ComputePipeline> {
        if let Some((_, p)) = self.pipelines.iter().find(|(s, _)| *s == shape) {
            return Ok(p.clone());
        }
        let what = format!("compiling {}", S::SHADER.label);
        let n = shape.links();
        let module = match self.modules.iter().find(|(k, _)| *k == n) {
            Some((_, m)) => m.clone(),
            None => {
                let m = scoped(device, &what, || {
                    create_module(device, &S::SHADER, precision, n)
                })?;
                self.modules.push((n, m.clone()));
                m
            }
        };
        let p = scoped(device, &what, || {
            create_pipeline(device, S::SHADER.label, &module, &shape.constants())
        })?;
        self.pipelines.push((shape, p.clone()));
        Ok(p)
    }
}

/// `shader` compiled for `n` links.
fn create_module(
    device: &wgpu::Device,
    shader: &ShaderText,
    precision: Precision,
    n: usize,
) -> wgpu::ShaderModule {
    let descriptor = wgpu::ShaderModuleDescriptor {
        label: Some(shader.label),
        source: wgpu::ShaderSource::Wgsl(shader.source(precision, n).into()),
    };
    // wgpu's bound on every loop (a counter that ends a loop after 2⁶⁴ turns) keeps drivers from
    // unrolling the shader's loops, so that its arrays go to memory and it runs slower. Bounds
    // checks stay on.
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    // SAFETY: `force_loop_bounding` may be off for shaders without infinite loops. Every loop of
    // a `ShaderText` runs over a range fixed by a constant or an override and changes its
    // counter only in its update step.
    #[allow(unsafe_code)]
    unsafe {
        device.create_shader_module_trusted(descriptor, checks)
    }
}

fn create_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    named: &[(String, f64)],
) -> wgpu::ComputePipeline {
    let constants: Vec<(&str, f64)> = named.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    })
}
