//! `riepbd fit` and `riepbd regress`: a Riemannian GMM from a CSV file of
//! demonstrations (EM, Alg. 2.1), and Gaussian mixture regression from some
//! of its parts to the others (eqs. 2.55–2.61).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use riepbd::io::{Demonstrations, Table, refuse_input_as_output, write_csv_rows};
use riepbd::manifold::{Manifold, Product, SharedManifold};
use riepbd::stats::{self, EmOptions, Gmr, GmrOptions, Init, KMeansOptions, Regularization};

use crate::located;
use crate::progress::{Progress, em_status};
use riepbd::io::model_file::{Model, ModelFile};

/// How EM starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum InitArg {
    /// K equal bins over time (the first coordinate when the first part is
    /// R1, the sample index within each demonstration otherwise).
    Kbins,
    /// Riemannian K-means, seeded by K-means++ (draws in proportion to the
    /// squared geodesic distance to the nearest centre so far).
    Kmeans,
}

/// What the data options of `fit` and `tp fit` share.
#[derive(Debug, clap::Args)]
pub(crate) struct DataArgs {
    /// CSV file: a header row, an optional demonstration column, the point
    /// coordinates in ambient order.
    #[arg(long)]
    pub(crate) data: PathBuf,
    /// The manifold, e.g. `R1*R3*Quat`, `R1*S2`, `SPD3`, `R1*(R3*Quat)*(R3*Quat)`.
    #[arg(long = "manifold")]
    pub(crate) spec: String,
    /// The point columns in ambient order (default: every column but the
    /// demonstration column, in file order).
    #[arg(long, value_delimiter = ',')]
    pub(crate) columns: Option<Vec<String>>,
    /// The column naming the demonstration of each row.
    #[arg(long = "label", default_value = "demo")]
    pub(crate) label: String,
    /// Number of Gaussian components K.
    #[arg(long = "components")]
    pub(crate) k: usize,
    /// Initialisation of EM.
    #[arg(long, value_enum, default_value = "kbins")]
    pub(crate) init: InitArg,
    /// Variance floor added to every covariance at each M-step.
    #[arg(long, default_value_t = 1e-6)]
    pub(crate) reg: f64,
    /// Seed of K-means' random draws (each of the --n-init runs draws from
    /// its own stream derived from it).
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Independent K-means initialisations, each followed by EM; the most
    /// likely mixture is kept (with --init kmeans; K-bins runs once).
    #[arg(long = "n-init", default_value_t = 1)]
    pub(crate) n_init: usize,
    /// EM stops when the average log-likelihood per sample changes by less.
    #[arg(long, default_value_t = 1e-5)]
    pub(crate) tol: f64,
    /// Cap on EM iterations.
    #[arg(long, default_value_t = 200)]
    pub(crate) max_iter: usize,
}

impl DataArgs {
    pub(crate) fn manifold(&self) -> Result<SharedManifold> {
        Ok(riepbd::manifold::spec::parse(&self.spec)?)
    }

    pub(crate) fn demonstrations(&self, m: &dyn Manifold) -> Result<Demonstrations> {
        Ok(Demonstrations::read(
            &self.data,
            m,
            self.columns.as_deref(),
            &self.label,
        )?)
    }

    pub(crate) fn em(&self) -> Result<EmOptions> {
        let opts = EmOptions::new()
            .regularization(Regularization::floor(self.reg))
            .tol(self.tol)
            .max_iter(self.max_iter)
            .n_init(self.n_init);
        opts.validate()
            .context("--reg / --tol / --max-iter / --n-init")?;
        Ok(opts)
    }

    pub(crate) fn kmeans(&self) -> KMeansOptions {
        KMeansOptions::new()
            .seed(self.seed)
            .regularization(Regularization::floor(self.reg))
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct FitArgs {
    #[command(flatten)]
    data: DataArgs,
    /// The model file to write (JSON).
    #[arg(long)]
    out: PathBuf,
}

pub(crate) fn fit(args: &FitArgs) -> Result<()> {
    let a = &args.data;
    refuse_input_as_output(&args.out, &[&a.data])?;
    let m = a.manifold()?;
    let demos = a.demonstrations(&*m)?;
    let data = demos.all_points();
    let samples = data.len() / m.ambient_dim();
    let labels;
    let init = match a.init {
        InitArg::Kbins => {
            let lengths: Vec<usize> = demos.demos.iter().map(|d| d.len()).collect();
            labels = stats::kbins_labels(&*m, &data, &lengths);
            Init::KBins(&labels)
        }
        InitArg::Kmeans => Init::KMeans(a.kmeans()),
    };
    let progress = Progress::start("fit");
    let fitted = stats::fit_with_progress(m.clone(), &data, a.k, init, &a.em()?, &mut |p| {
        progress.set(|| em_status(p));
    });
    drop(progress);
    let (gmm, report) = fitted
        .map_err(|e| located::in_demonstrations(e.into(), &demos))
        .with_context(|| format!("fitting {} components to {}", a.k, a.data.display()))?;
    let file = ModelFile::fitted(
        &a.spec,
        &a.data.display().to_string(),
        demos.columns.clone(),
        demos.demos.len(),
        samples,
        &report,
        a.reg,
        Model::Gmm(gmm),
    );
    let (ll, bic) = (file.fit.log_likelihood, file.fit.bic);
    file.write(&args.out)?;
    for w in file.fit.warnings(&a.data) {
        eprintln!("warning: {w}");
    }
    println!(
        "GMM with K = {} on {} ({} demonstrations, {samples} samples): average log-likelihood {ll:.4}, \
         BIC {bic:.1}, {} EM iterations{}{}; written to {}",
        a.k,
        m.label(),
        demos.demos.len(),
        report.iterations,
        if report.converged {
            ""
        } else {
            " (NOT converged: raise --max-iter)"
        },
        file.fit.runs_note(),
        args.out.display()
    );
    Ok(())
}

#[derive(Debug, clap::Args)]
pub(crate) struct RegressArgs {
    /// A GMM written by `riepbd fit`.
    #[arg(long)]
    model: PathBuf,
    /// The input parts (indices into the manifold's parts), e.g. `0` for time.
    #[arg(long = "in", value_delimiter = ',', required = true)]
    input: Vec<usize>,
    /// CSV of queries whose header names the input columns.
    #[arg(long)]
    data: PathBuf,
    /// CSV to write: the input columns, mean_0…, then cov_0_0… (row-major,
    /// in the output tangent space).
    #[arg(long)]
    out: PathBuf,
    /// Write the conditional mixture instead of one Gaussian per query: a
    /// row per query and component, with `component` (its index among the
    /// query's components) and `weight` after the input columns and each covariance in the tangent space at its own mean
    /// (components of negligible weight are left out).
    #[arg(long)]
    mixture: bool,
    /// Write the means alone, without the cov_ columns (the same means,
    /// computed faster: no covariance is transported).
    #[arg(long = "no-cov", conflicts_with = "mixture")]
    no_cov: bool,
}

/// The column names of parts `parts` of a product with columns `columns`.
pub(crate) fn part_columns(product: &Product, columns: &[String], parts: &[usize]) -> Vec<String> {
    parts
        .iter()
        .flat_map(|&p| columns[product.point_range(p)].iter().cloned())
        .collect()
}

/// Checks part indices against a product of `len` parts.
pub(crate) fn check_parts(parts: &[usize], len: usize, model: &Path, spec: &str) -> Result<()> {
    for (i, &p) in parts.iter().enumerate() {
        if p >= len {
            bail!(
                "--in {p}: {} ({spec}) has parts 0..{}",
                model.display(),
                len.saturating_sub(1)
            );
        }
        if parts[..i].contains(&p) {
            bail!("--in names part {p} twice");
        }
    }
    Ok(())
}

pub(crate) fn regress(args: &RegressArgs) -> Result<()> {
    refuse_input_as_output(&args.out, &[&args.model, &args.data])?;
    let file = ModelFile::read(&args.model)?;
    let gmm = file.gmm(&args.model)?;
    let Some(product) = gmm.manifold().as_product() else {
        bail!(
            "{}: regression needs a product manifold with input and output parts, not {}",
            args.model.display(),
            file.spec
        );
    };
    check_parts(&args.input, product.len(), &args.model, &file.spec)?;
    let gmr = Gmr::new(gmm, &args.input, GmrOptions::default())
        .with_context(|| format!("preparing regression from parts {:?}", args.input))?;
    let input_columns = part_columns(product, &file.columns, &args.input);
    let out_m = gmr.output_manifold();
    let (m, d) = (out_m.ambient_dim(), out_m.dim());
    let mut header = input_columns.clone();
    if args.mixture {
        header.extend(["component".to_string(), "weight".to_string()]);
    }
    header.extend((0..m).map(|i| format!("mean_{i}")));
    if !args.no_cov {
        header.extend((0..d).flat_map(|i| (0..d).map(move |j| format!("cov_{i}_{j}"))));
    }
    let w = input_columns.len();
    let (mut count, mut means, mut covs) = (0, Vec::new(), Vec::new());
    // The queries are read, predicted and written a chunk at a time, so
    // memory does not grow with the file.
    let progress = Progress::start("regress");
    write_csv_rows(&args.out, &header, |out| {
        count = Table::read_chunks(&args.data, crate::STREAM_CHUNK, |query| -> Result<()> {
            progress.set(|| format!("{} queries predicted", out.written()));
            let cols = query.select(Some(&input_columns), &[])?;
            let inputs = query.points(&**gmr.input_manifold(), &cols)?;
            let n = query.len();
            let mut row = Vec::with_capacity(header.len());
            if args.mixture {
                for (i, x) in inputs.chunks_exact(w).enumerate() {
                    let mixture = gmr.predict_mixture(x).map_err(|e| {
                        let at_row = riepbd::stats::StatsError::DataPoint {
                            row: i,
                            source: Box::new(e),
                        };
                        located::in_table(at_row.into(), query)
                    });
                    let mixture = mixture
                        .with_context(|| format!("regression on {}", args.data.display()))?;
                    for (c, (weight, g)) in mixture
                        .priors()
                        .iter()
                        .zip(mixture.components())
                        .enumerate()
                    {
                        row.clear();
                        row.extend_from_slice(x);
                        row.extend([c as f64, *weight]);
                        row.extend_from_slice(g.mean());
                        row.extend_from_slice(g.cov());
                        out.push(&row)?;
                    }
                }
                return Ok(());
            }
            means.resize(n * m, 0.0);
            let predicted = if args.no_cov {
                gmr.predict_means_into(&inputs, &mut means)
            } else {
                covs.resize(n * d * d, 0.0);
                gmr.predict_batch_into(&inputs, &mut means, &mut covs)
            };
            predicted
                .map_err(|e| located::in_table(e.into(), query))
                .with_context(|| format!("regression on {}", args.data.display()))?;
            for i in 0..n {
                row.clear();
                row.extend_from_slice(&inputs[i * w..(i + 1) * w]);
                row.extend_from_slice(&means[i * m..(i + 1) * m]);
                if !args.no_cov {
                    row.extend_from_slice(&covs[i * d * d..(i + 1) * d * d]);
                }
                out.push(&row)?;
            }
            Ok(())
        })?;
        Ok::<(), anyhow::Error>(())
    })?;
    drop(progress);
    println!(
        "{count} predictions of {} from {} written to {}",
        out_m.label(),
        gmr.input_manifold().label(),
        args.out.display()
    );
    Ok(())
}
