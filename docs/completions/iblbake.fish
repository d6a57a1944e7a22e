# Print an optspec for argparse to handle cmd's options that are independent of any subcommand.
function __fish_iblbake_global_optspecs
    string join \n h/help V/version
end

function __fish_iblbake_needs_command
    # Figure out if the current invocation already has a command.
    set -l cmd (commandline -opc)
    set -e cmd[1]
    argparse -s (__fish_iblbake_global_optspecs) -- $cmd 2>/dev/null
    or return
    if set -q argv[1]
        # Also print the command, so this can be used to figure out what it is.
        echo $argv[1]
        return 1
    end
    return 0
end

function __fish_iblbake_using_subcommand
    set -l cmd (__fish_iblbake_needs_command)
    test -z "$cmd"
    and return 1
    contains -- $cmd[1] $argv
end

complete -c iblbake -n "__fish_iblbake_needs_command" -s h -l help -d 'Print help'
complete -c iblbake -n "__fish_iblbake_needs_command" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "info" -d 'Print a probe\'s size, channels, per-channel statistics, counts of NaN / Inf / negative texels, solid-angle-weighted mean radiance and brightest texel'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "bake" -d 'Bake a probe into the specular cube, irradiance cube, SH9, the Schlick and Smith LUTs and the glTF / X3D manifests (docs/conventions.md)'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "batch" -d 'Bake every job of a jobs file (TOML: [defaults] and [[job]] tables of bake options, each job a probe path or glob and an output pattern with {stem}; docs/pipelines.md), in parallel and incrementally; or emit a Ninja file or a Slurm job array that does'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "plan" -d 'Print what a scene-aware bake of PROBE for SCENE would compute: the outputs, the specular roughness range and exact mips, irradiance / SH, sheen, the LUTs, what is skipped and why, and the used materials'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "lut" -d 'Build a split-sum BRDF look-up table (docs/conventions.md, "Split-sum BRDF look-up table"): x = NdotV, y = perceptual roughness, texel centres'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "preview" -d 'Render a bake on the sphere ladder of docs/preview.md (roughness 0..1 x metallic 1/0, two diffuse spheres) with the split sum and the bake\'s own LUT, tone-mapped (exposure, clamp, sRGB) and labelled: an 8-bit sRGB PNG'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "bench" -d 'Measure time against error: sweep the fast path\'s knobs over the probes, time whole bakes (median of --runs after a warm-up) and compare every point with the brute-force reference; writes raw.csv, summary.md, plot.png and plot.svg'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "generate" -d 'Write the generated reference: docs/cli.md, the man pages and the shell completions (the tests check the committed copies against it)'
complete -c iblbake -n "__fish_iblbake_needs_command" -f -a "help" -d 'Print this message or the help of the given subcommand(s)'
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -l layout -d 'The image\'s layout (default: from its size), as `bake --layout`' -r -f -a "equirect\t'Lat-long, 2:1 (the contract\'s equirect)'
hcross\t'Horizontal cross, 4N x 3N: +Y above +Z; -X, +Z, +X, -Z in the middle row; -Y below (cmft, cmgen, DirectXTex h-cross, O3DE)'
htee\t'Horizontal tee, 4N x 3N: +Y above +Z in the first column; +Z, +X, -Z, -X in the middle row; -Y below (DirectXTex h-tee)'
vcross\t'Vertical cross, 3N x 4N: as the horizontal one with -Z below -Y, turned 180 degrees (cmft, cmgen, O3DE, DirectXTex v-cross-fnz, HDRShop probes)'
vcross-unrotated\t'Vertical cross with -Z stored unturned (DirectXTex\'s default v-cross)'
hstrip\t'Six faces side by side, 6N x N, +X to -Z (cmft, DirectXTex h-strip)'
vstrip\t'Six faces stacked, N x 6N, +X to -Z (cmft, DirectXTex v-strip)'
faces\t'Six face files (`--faces`)'"
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -l faces -d 'Six face files instead of PROBE, as `bake --faces`' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -l exposure -d 'Exposure of an LDR probe in stops, as `bake --exposure`' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -l json -d 'Print JSON instead of text'
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand info" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -s o -l output -d 'Output folder (created if missing). In a jobs file: a pattern with {stem}' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l layout -d 'The probe image\'s layout: equirect, hcross, htee, vcross, vcross-unrotated, hstrip, vstrip (default: from its size: 2:1 equirect, 4:3 hcross, 3:4 vcross, 6:1 hstrip, 1:6 vstrip; docs/conventions.md, "Cube probes")' -r -f -a "equirect\t'Lat-long, 2:1 (the contract\'s equirect)'
hcross\t'Horizontal cross, 4N x 3N: +Y above +Z; -X, +Z, +X, -Z in the middle row; -Y below (cmft, cmgen, DirectXTex h-cross, O3DE)'
htee\t'Horizontal tee, 4N x 3N: +Y above +Z in the first column; +Z, +X, -Z, -X in the middle row; -Y below (DirectXTex h-tee)'
vcross\t'Vertical cross, 3N x 4N: as the horizontal one with -Z below -Y, turned 180 degrees (cmft, cmgen, O3DE, DirectXTex v-cross-fnz, HDRShop probes)'
vcross-unrotated\t'Vertical cross with -Z stored unturned (DirectXTex\'s default v-cross)'
hstrip\t'Six faces side by side, 6N x N, +X to -Z (cmft, DirectXTex h-strip)'
vstrip\t'Six faces stacked, N x 6N, +X to -Z (cmft, DirectXTex v-strip)'
faces\t'Six face files (`--faces`)'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l faces -d 'Six face files instead of PROBE: +X,-X,+Y,-Y,+Z,-Z comma-separated, or one path with {face} (px..nz, posx..negz, +x..-z or positive_x..negative_z). Command line only: a job names one probe file' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l exposure -d 'Exposure of an LDR (PNG, JPEG) probe in stops: linear values times 2^EV (default 0)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l depfile -d 'Write a Make/Ninja depfile naming the probe against the bake\'s primary output, DIR/.iblbake-set.json (refreshed by an up-to-date skip too). It must lie outside the output folder, in a folder that exists' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l size -d 'Specular level-0 face size (power of two)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l min-face -d 'Smallest specular face; mips run from --size down to it' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l irradiance-size -d 'Irradiance cube face size' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l roughness-map -d 'Roughness per mip: linear (r = m/(M-1)) or filament (m/(M-1) = r(2-r))' -r -f -a "linear\t'The contract\'s default: r = m / (M - 1)'
filament\t'Filament\'s fit: m / (M - 1) = r (2 - r), so r = 1 - sqrt(1 - m / (M - 1))'
babylon\t'Babylon.js\'s lookup inverted: lod = log2(S alphaG) (M - 1) / log2(S) with alphaG = r^2 + 0.0005 and S the level-0 face, so level m >= 1 holds r = sqrt(S^(m / (M - 1) - 1) - 0.0005); level 0 stays r = 0 (the box resample), which Babylon reads for every r below level 1\'s (`plan::target`)'
babylon-env\t'Babylon.js\'s `.env` (the babylon-env target): the same lookup with the file\'s `lodGenerationScale` [`BABYLON_ENV_LOD_SCALE`] (Babylon\'s own filter\'s, which keeps the roughest lookups off the 1 x 1 and 2 x 2 levels of the chain the format requires): lod = 0.8 log2(S alphaG), so level m >= 1 holds r = sqrt(min(2^(m / 0.8) / S - 0.0005, 1)), the levels past r = 1 repeating it'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l format -d 'Pixel format of the cubes (bc6h: BC6H blocks, 1 byte per texel, for the targets whose engine uploads them; docs/conventions.md, "Cube formats")' -r -f -a "rgba16f\t'R16G16B16A16_SFLOAT'
rgba32f\t'R32G32B32A32_SFLOAT'
rgb9e5\t'E5B9G9R9_UFLOAT_PACK32 (shared exponent)'
b10g11r11\t'B10G11R11_UFLOAT_PACK32'
bc6h\t'BC6H_UFLOAT_BLOCK (1 byte per texel; DDS: DXGI_FORMAT_BC6H_UF16)'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l zstd -d 'Supercompress every KTX2 cube with zstd at this level (1..=22; KTX2 supercompression scheme 2), for the targets whose loader inflates it' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l target -d 'The engines to write for, comma-separated: contract (the files of docs/conventions.md), three, babylon, babylon-env, x3dom, bevy, sample-viewer, filament, cesium. One target writes into DIR, several into DIR/TARGET/ (docs/conventions.md, "Targets")' -r -f -a "contract\t'The contract\'s files (docs/conventions.md), unchanged'
three\t'three.js (r187): a prefiltered `CompressedCubeTexture` (`isPMREMTexture`) mirrored in x, Filament\'s mapping, and an ES-module loader'
babylon\t'Babylon.js (9.x): glTF 2.0 `EXT_lights_image_based`, RGBD PNG faces, SH x pi'
x3dom\t'X3DOM 1.8.3: the paper\'s `PhysicalEnvironmentLight` with Direct3D 9 DDS cubes and a seven-level chain'
bevy\t'Bevy (`bevy_pbr` `environment_map.wgsl`): KTX2 cubes mirrored in z, linear mapping, the irradiance cube as `diffuse_map`'
sample-viewer\t'The Khronos glTF Sample Viewer (glTF-Sample-Renderer): GGX and Lambertian KTX2 cubes turned for its default `u_EnvRotation` (90 degrees about y), the linear mapping, and the height-correlated GGX LUT as an 8-bit PNG'
filament\t'Filament (google/filament, cmgen\'s output as `ktxreader` loads it): a KTX1 IBL cube at Filament\'s mapping, unmirrored, and its pre-scaled SH'
babylon-env\t'Babylon.js\'s own prefiltered environment, `.env` (`EnvironmentTextureTools`): RGBD PNG faces of the whole chain to 1 x 1, mirrored in x, and the spherical polynomial'
cesium\t'CesiumJS (1.145) `ImageBasedLighting`: an RGBA16F KTX2 cube turned a quarter about y, the linear mapping, and the nine SH coefficients in its form'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l outputs -d 'What to bake, comma-separated (default: all but charlie; with --scene: the scene\'s plan, and a list given with --scene must be a subset of it)' -r -f -a "specular\t'specular.ktx2'
irradiance\t'irradiance.ktx2'
sh\t'sh9.json'
lut\t'brdf_schlick.{png,ktx2}, brdf_smith.{png,ktx2}'
manifest\t'ibl.gltf.json, ibl.x3d'
charlie\t'charlie.ktx2 (the sheen cube) and brdf_charlie.png (the Charlie LUT); not in the default set'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l quality -d 'How: draft, default or high (the fast path, docs/architecture.md), or reference (f64 brute force over every probe texel; small probes)' -r -f -a "draft\t'The fast path\'s fastest preset'
default\t'The fast path\'s default preset (the knee of the measured front)'
high\t'The fast path\'s most accurate preset'
reference\t'f64 brute force over every probe texel (small probes)'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l tolerance -d 'The error the fast path may make per texel, as a fraction of its radiance, 0.0001 to 0.1 (replaces the preset\'s: draft 0.02, default 0.005, high 0.001)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l backend -d 'Where to compute: auto (the default: a hardware Vulkan/Metal/DX12 adapter if one opens, else the CPU; given explicitly, or on a terminal, it says which and why in one line), cpu, or gpu (an error without an adapter)' -r -f -a "auto\t'A hardware GPU adapter when one opens, else the CPU'
cpu\t'The CPU'
gpu\t'A GPU adapter (a software one included), or an error'"
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l scene -d 'A scene (glTF 2.0 .gltf / .glb, the paper\'s glTF 1.0 XYZ_materials_pbr, or X3D with PhysicalMaterial): bake only what its used materials can sample (`iblbake plan` shows the plan); the other specular mips get a cheap fill (the 2x2 mean of the mip above), listed in the cube\'s iblbake.exactLevels. In a jobs file: a pattern with {stem}' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l asset-root -d 'With --scene: a folder besides the scene\'s own whose files its URIs may name (repeatable). Any other URI is refused with a warning' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l max-memory -d 'Memory the bake may use, e.g. 4G or 512M (default: three quarters of RAM). A bake that would need more is refused before any work, saying what it needs' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l sanitize -d 'Replace NaN and -Inf by 0 and +Inf by the largest finite value instead of failing'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l no-lut-cache -d 'Build the LUTs instead of reusing them from the cache (IBLBAKE_CACHE_DIR, else $XDG_CACHE_HOME/iblbake, else ~/.cache/iblbake). Outputs are identical either way'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l keep-background -d 'With --scene: keep specular level 0 exact for a skybox drawn from mip 0 (the bake computes level 0 exactly in any case: it is the source pass)'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l shrink -d 'With --scene: take the smaller face the plan offers (`iblbake plan`\'s "shrink": same level count and mapping, when no material reads level 0)'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l json -d 'Print a JSON summary (files, sizes, stage times, warnings) on stdout'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l incremental -d 'Skip the bake when the output folder already holds this very bake (same probe bytes, settings, backend and tool version) with every file intact'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l force -d 'Move the files in DIR that are not its iblbake set\'s (by content) aside, into DIR.iblbake-foreign-N beside it, instead of refusing the bake'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -l paranoid -d 'With --incremental: rehash the probe and scene files even when their size, mtime and inode are those the record holds'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand bake" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -s j -l jobs -d 'Jobs at once (default: the cores). Their kernels share one pool of --threads threads, so -j 1 bakes one probe at a time on every core' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l threads -d 'Threads of the pool every job\'s kernels share (default: the cores, or RAYON_NUM_THREADS); at least -j' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l only -d 'Only these jobs: comma-separated indices (0-based, as Slurm array task ids) or output folders' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l emit -d 'Print a build.ninja (one edge per job, with depfiles) or a Slurm job-array script (one task per job) on stdout instead of baking' -r -f -a "ninja\t'A build.ninja with one edge per job (depfile, deps = gcc)'
slurm\t'A Slurm job-array script with one array task per job'"
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l max-memory -d 'Memory the whole batch may use, e.g. 16G (default: three quarters of RAM), shared equally by the -j jobs at once; a job that would need more than its share fails before any work, saying what it needs' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l force -d 'Rebake every job, even those whose folder is up to date, and move the files in an output folder that are not its set\'s aside (as bake --force) instead of failing the job'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l paranoid -d 'Rehash every probe and scene file for the up-to-date check, even when their size, mtime and inode are those the record holds'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l json -d 'Print one JSON record per job on stdout (probe, output, files, seconds, up_to_date, warnings, error), one line each'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -l depfiles -d 'Write every job\'s depfile (its `depfile`, else OUTPUT.d beside the folder); without it only the jobs that name a depfile write one'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand batch" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l scene -d 'The scene (glTF 2.0 .gltf / .glb, glTF 1.0 XYZ_materials_pbr, X3D)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l size -d 'Specular level-0 face size (power of two)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l min-face -d 'Smallest specular face' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l roughness-map -d 'Roughness per mip: linear (r = m/(M-1)) or filament (m/(M-1) = r(2-r))' -r -f -a "linear\t'The contract\'s default: r = m / (M - 1)'
filament\t'Filament\'s fit: m / (M - 1) = r (2 - r), so r = 1 - sqrt(1 - m / (M - 1))'
babylon\t'Babylon.js\'s lookup inverted: lod = log2(S alphaG) (M - 1) / log2(S) with alphaG = r^2 + 0.0005 and S the level-0 face, so level m >= 1 holds r = sqrt(S^(m / (M - 1) - 1) - 0.0005); level 0 stays r = 0 (the box resample), which Babylon reads for every r below level 1\'s (`plan::target`)'
babylon-env\t'Babylon.js\'s `.env` (the babylon-env target): the same lookup with the file\'s `lodGenerationScale` [`BABYLON_ENV_LOD_SCALE`] (Babylon\'s own filter\'s, which keeps the roughest lookups off the 1 x 1 and 2 x 2 levels of the chain the format requires): lod = 0.8 log2(S alphaG), so level m >= 1 holds r = sqrt(min(2^(m / 0.8) / S - 0.0005, 1)), the levels past r = 1 repeating it'"
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l asset-root -d 'A folder besides the scene\'s own whose files its URIs may name (repeatable)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l max-memory -d 'Memory the scene\'s files and textures may use, e.g. 512M (default: three quarters of RAM)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l keep-background -d 'Keep specular level 0 exact (a skybox drawn from mip 0)'
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -l json -d 'Print JSON instead of text'
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand plan" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -l variant -d 'Which integral: schlick (k = alpha/2), schlick-analytic (k = (r+1)^2/8), smith, smith-correlated, multiscatter (R = B, G = A + B), charlie (sheen albedo in R)' -r -f -a "schlick\t'Schlick-GGX G1 with the IBL remapping k = alpha / 2 (Karis 2013). R = A, G = B'
schlick-analytic\t'Schlick-GGX G1 with the analytic-light remapping k = (r + 1)^2 / 8. R = A, G = B. Offered for engines that use it; Karis: too dark at grazing angles for IBL'
smith\t'Separable Smith-GGX G = G1(l) G1(v). R = A, G = B'
smith-correlated\t'Height-correlated Smith-GGX (Heitz 2014). R = A, G = B'
multiscatter\t'Filament\'s multiscatter DFG pair with height-correlated Smith: R = B, G = A + B, so the single-scatter response is mix(R, G, F0) and the energy compensation is 1 + F0 (1 / G - 1)'
charlie\t'Sheen directional albedo with the Charlie NDF (alpha = r^2) and Ashikhmin visibility: R = Integral D V (n.l) dl, G = 0'"
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -l size -d 'Size: N (square) or WxH, each side 1..=1024' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -s o -l output -d 'Output file; the extension picks the container: .ktx2, .png (16-bit), .exr (f32), or source code: .h (a C/C++ array), .inc (the bare list, as Filament\'s dfg.inc), .rs (a Rust const), exact f32 values (or f16 bits with --format rg16f)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -l format -d 'Pixel format of a .ktx2 output (default rg16f; .png is 16-bit, .exr f32), or of a source output (default rg32f: f32 literals; rg16f: f16 bits)' -r -f -a "rg16f\t'R16G16_SFLOAT'
rg32f\t'R32G32_SFLOAT'"
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -l zstd -d 'Supercompress a .ktx2 output with zstd at this level (1..=22)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -l backend -d 'Where to compute: auto (the default: a hardware Vulkan/Metal/DX12 adapter if one opens, else the CPU; given explicitly, or on a terminal, it says which and why in one line), cpu, or gpu (an error without an adapter)' -r -f -a "auto\t'A hardware GPU adapter when one opens, else the CPU'
cpu\t'The CPU'
gpu\t'A GPU adapter (a software one included), or an error'"
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand lut" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -s o -l output -d 'Output PNG' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l exposure -d 'Linear scale of the lit radiance before the clamp' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l scene-json -d 'Also write the scene (camera, spheres, exposure) as JSON, for other renderers' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l compare -d 'Compare an engine\'s screenshot of the scene (8-bit PNG of the bare size) with the bare render: prints per-pixel difference statistics (8-bit levels, away from silhouettes) as JSON' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l diff -d 'With --compare: write the difference picture here (grey x8, red above --levels, blue not compared)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l levels -d 'With --compare: the per-pixel tolerance in 8-bit levels for --diff\'s red' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -l bare -d 'The render alone, without labels (the image engines are compared with)'
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -s h -l help -d 'Print help'
complete -c iblbake -n "__fish_iblbake_using_subcommand preview" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -s o -l output -d 'Report folder (default: docs/bench/<date>-<cores>cpu-<arch>)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l runs -d 'Timed runs per point, after one warm-up run' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l baseline -d 'Another iblbake binary to time side by side with this one (as processes)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l family -d 'Only the generated sun family: SEED,COUNT members at 512x256 and 1024x512, every preset, every mip against the independent checker, written to family.md in the report folder (minutes per member)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l face -d 'With --formats or --charlie: the faces to run instead (comma-separated)' -r
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l quick -d 'The presets only (no sweep)'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l no-scaling -d 'Skip the scaling series (face 64..2048, probe 1024x512..8192x4096)'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l formats -d 'Only the size axis: bytes, encode time and decoded error per cube format x zstd level of the sunset\'s (else the first probe\'s) specular cube at face 256 and 1024 (64 with --quick), into <output>-formats'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -l charlie -d 'Only the Charlie (sheen) cube: per probe, preset (draft, default) and face (128, 256, 512), every mip\'s median time beside its error against the brute force, written to charlie.md in the report folder. With --family SEED,COUNT: the family\'s members (512x256 and 1024x512) after the probes'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -s h -l help -d 'Print help'
complete -c iblbake -n "__fish_iblbake_using_subcommand bench" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand generate" -s o -l output -d 'The folder to write under (the repository\'s root: docs/ is made below it)' -r -F
complete -c iblbake -n "__fish_iblbake_using_subcommand generate" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c iblbake -n "__fish_iblbake_using_subcommand generate" -s V -l version -d 'Print version'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "info" -d 'Print a probe\'s size, channels, per-channel statistics, counts of NaN / Inf / negative texels, solid-angle-weighted mean radiance and brightest texel'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "bake" -d 'Bake a probe into the specular cube, irradiance cube, SH9, the Schlick and Smith LUTs and the glTF / X3D manifests (docs/conventions.md)'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "batch" -d 'Bake every job of a jobs file (TOML: [defaults] and [[job]] tables of bake options, each job a probe path or glob and an output pattern with {stem}; docs/pipelines.md), in parallel and incrementally; or emit a Ninja file or a Slurm job array that does'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "plan" -d 'Print what a scene-aware bake of PROBE for SCENE would compute: the outputs, the specular roughness range and exact mips, irradiance / SH, sheen, the LUTs, what is skipped and why, and the used materials'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "lut" -d 'Build a split-sum BRDF look-up table (docs/conventions.md, "Split-sum BRDF look-up table"): x = NdotV, y = perceptual roughness, texel centres'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "preview" -d 'Render a bake on the sphere ladder of docs/preview.md (roughness 0..1 x metallic 1/0, two diffuse spheres) with the split sum and the bake\'s own LUT, tone-mapped (exposure, clamp, sRGB) and labelled: an 8-bit sRGB PNG'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "bench" -d 'Measure time against error: sweep the fast path\'s knobs over the probes, time whole bakes (median of --runs after a warm-up) and compare every point with the brute-force reference; writes raw.csv, summary.md, plot.png and plot.svg'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "generate" -d 'Write the generated reference: docs/cli.md, the man pages and the shell completions (the tests check the committed copies against it)'
complete -c iblbake -n "__fish_iblbake_using_subcommand help; and not __fish_seen_subcommand_from info bake batch plan lut preview bench generate help" -f -a "help" -d 'Print this message or the help of the given subcommand(s)'
