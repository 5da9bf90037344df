using System;
using System.Collections.Generic;
using System.Linq;
using System.Threading;
using System.Threading.Tasks;
using GH_IO.Serialization;
using Grasshopper.Kernel;
using Rhino;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Where every background job waits before its work runs: nothing holds them unless
    /// a test closes the gate, to change an input while a job is certainly still in flight
    /// (a quick job would otherwise finish before the change).</summary>
    internal static class BackgroundGate
    {
        /// <summary>While set (and not signalled), jobs wait here; a cancelled job stops waiting.</summary>
        internal static volatile ManualResetEventSlim Hold;

        internal static void Pass(CancellationToken cancel)
        {
            Hold?.Wait(cancel);
        }
    }

    /// <summary>What the tests read of any background component.</summary>
    internal interface IBackgroundWork
    {
        bool Running { get; }
        /// <summary>No task of it runs or waits, and every dropped result is released.</summary>
        bool Quiet { get; }
        int JobsStarted { get; }
        int JobsDropped { get; }
        int JobsSkipped { get; }
    }

    /// <summary>A component whose work runs on background tasks, so that a long scan or
    /// reconstruction never blocks Rhino: each solution reads one request per item, starts a task
    /// for each request it has no job for, and returns at once. Jobs are kept by the key of their
    /// request, so a solution with unchanged inputs reuses them; a job no item asks for any more is
    /// cancelled and its result released. Cancelled too by the CancelInput, and when the component
    /// is removed or its document closes.
    ///
    /// A finished job asks for a new solution, which shows its result (or error) on its item:
    /// from the UI thread (RhinoApp.InvokeOnUiThread) it schedules one (GH_Document.ScheduleSolution,
    /// which runs after any solution under way and merges with other requests) whose callback
    /// expires this component. Grasshopper erases a schedule when another solution starts first;
    /// then, once that solution has ended, a result still waiting is scheduled again. Progress
    /// updates the component's message and repaints the canvas, at most ten times a second.</summary>
    public abstract class BackgroundComponent<TRequest, TResult> : GH_Component, IBackgroundWork
        where TRequest : class
        where TResult : class
    {
        private const int ProgressIntervalMs = 100;

        private sealed class Job
        {
            internal string Key;
            internal Task<TResult> Task;
            internal readonly CancellationTokenSource Cancel = new CancellationTokenSource();
            /// <summary>The last progress report ("reconstruct 40 %"), written by the task.</summary>
            internal volatile string Progress = "queued";
            /// <summary>Whether a solution has shown the finished task's outcome.</summary>
            internal bool Shown;
            /// <summary>Whether a solution was asked for to show it.</summary>
            internal bool ShowRequested;
            /// <summary>No item asks for it any more (cancelled, its result released).</summary>
            internal bool Dropped;
            /// <summary>Completes Task; the work runs when a slot is free (Launch).</summary>
            internal readonly TaskCompletionSource<TResult> Outcome = new TaskCompletionSource<TResult>();
            internal Func<TResult> Run;
        }

        /// <summary>At most this many of the component's tasks run at once; the others wait, and a
        /// job dropped while waiting (a slider dragged on) never runs.</summary>
        private static readonly int Slots = Math.Max(1, Environment.ProcessorCount);
        private readonly object slotGate = new object();
        private readonly Queue<Job> waiting = new Queue<Job>();
        private int runningTasks;

        /// <summary>Jobs started, dropped (cancelled: inputs changed, Cancel, removal, closing) and
        /// dropped before they ran; the tests read them.</summary>
        private int jobsStarted, jobsDropped, jobsSkipped;
        private int pendingReleases;

        bool IBackgroundWork.Quiet
        {
            get
            {
                lock (slotGate)
                {
                    return runningTasks == 0 && waiting.Count == 0 && Volatile.Read(ref pendingReleases) == 0;
                }
            }
        }

        int IBackgroundWork.JobsStarted => jobsStarted;
        int IBackgroundWork.JobsDropped => jobsDropped;
        int IBackgroundWork.JobsSkipped => Volatile.Read(ref jobsSkipped);

        /// <summary>The jobs of the last solution, by item (null where an item had no request).</summary>
        private List<Job> jobs = new List<Job>();
        private List<Job> solving = new List<Job>();
        /// <summary>A solution this component scheduled and whose callback has not run yet.</summary>
        private bool scheduled;
        /// <summary>A solution started before the scheduled one, erasing it.</summary>
        private bool erased;
        private GH_Document watched;
        private int progressPosted;
        private long lastProgressTicks;

        protected BackgroundComponent(string name, string nickname, string description, string subCategory = Tab.Scan)
            : base(name, nickname, description, Tab.Name, subCategory)
        {
        }

        /// <summary>The request of this item, null for nothing to do; throws (or reports and
        /// returns null) when an input is wrong. Runs on the UI thread: read inputs only.</summary>
        protected abstract TRequest Read(IGH_DataAccess DA);

        /// <summary>Identifies a request: equal keys are the same work.</summary>
        protected abstract string Key(TRequest request);

        /// <summary>The work, on a background task; may throw. progress takes a short text.</summary>
        protected abstract TResult Work(TRequest request, Action<string> progress, CancellationToken cancel);

        /// <summary>Sets this item's outputs from its result (UI thread; every solution that shows it).</summary>
        protected abstract void Show(IGH_DataAccess DA, TResult result);

        /// <summary>Frees a result no item shows any more (UI thread): its textures' native memory
        /// (goo elsewhere makes it again if used), the Rhino objects made for it.</summary>
        protected virtual void Release(TResult result) { }

        /// <summary>Whether an item without a request keeps its last result (the calibrations and
        /// Scan Sample between presses) instead of showing nothing.</summary>
        protected virtual bool HoldsLastResult => false;

        /// <summary>Archives an item's held result (HoldsLastResult) with the definition, so that the
        /// definition opened again shows it without running again (files written by a press stay
        /// what they were); false: not archived.</summary>
        protected virtual bool WriteHeld(GH_IWriter writer, TResult result) => false;

        /// <summary>The held result WriteHeld archived, or null.</summary>
        protected virtual TResult ReadHeld(GH_IReader reader) => null;

        public override bool Write(GH_IWriter writer)
        {
            if (HoldsLastResult)
            {
                for (int item = 0; item < jobs.Count; ++item)
                {
                    Job job = jobs[item];
                    if (job != null && job.Task.Status == TaskStatus.RanToCompletion)
                    {
                        WriteHeld(writer.CreateChunk("held", item), job.Task.Result);
                    }
                }
            }
            return base.Write(writer);
        }

        public override bool Read(GH_IReader reader)
        {
            jobs = new List<Job>();
            for (int item = 0; HoldsLastResult; ++item)
            {
                GH_IReader chunk = reader.FindChunk("held", item);
                TResult result = chunk == null ? null : ReadHeld(chunk);
                if (chunk == null)
                {
                    break;
                }
                var job = new Job { Key = "held" };
                job.Task = job.Outcome.Task;
                job.Outcome.SetResult(result);
                jobs.Add(result == null ? null : job);
            }
            return base.Read(reader);
        }

        /// <summary>The index of a boolean input that cancels the running work while true (a
        /// button), or -1.</summary>
        protected virtual int CancelInput => -1;

        /// <summary>Whether a task of the current items is still running (the tests wait for none).</summary>
        bool IBackgroundWork.Running => OwnWorkRunning() || jobs.Concat(solving).Any(j => j != null
            && (!j.Task.IsCompleted || (!j.Shown && !j.ShowRequested && !j.Dropped)));

        /// <summary>Whether work of the component's own (not a job) is still running.</summary>
        protected virtual bool OwnWorkRunning() => false;

        protected override void BeforeSolveInstance()
        {
            solving = new List<Job>();
            // Show may set it (Reconstruct: whether it wrote its outputs); else what runs, or nothing.
            Message = null;
        }

        protected sealed override void SolveInstance(IGH_DataAccess DA)
        {
            bool cancel = false;
            if (CancelInput >= 0 && DA.GetData(CancelInput, ref cancel) && cancel)
            {
                foreach (Job running in jobs.Where(j => j != null && !j.Task.IsCompleted))
                {
                    running.Cancel.Cancel();
                }
            }
            Job job = null;
            try
            {
                TRequest request = Read(DA);
                if (request != null)
                {
                    string key = Key(request);
                    job = solving.Concat(jobs).FirstOrDefault(j => j != null && j.Key == key) ?? Start(key, request);
                }
                else if (HoldsLastResult && DA.Iteration < jobs.Count)
                {
                    job = jobs[DA.Iteration];
                }
            }
            catch (Exception error)
            {
                Tab.Report(this, DA.Iteration, error);
            }
            solving.Add(job);
            if (job != null && job.Task.IsCompleted)
            {
                job.Shown = true;
                if (job.Task.Status == TaskStatus.RanToCompletion)
                {
                    Show(DA, job.Task.Result);
                    return;
                }
                Tab.Report(this, DA.Iteration, job.Task.Exception?.GetBaseException() ?? new OperationCanceledException());
            }
            // Pending or failed: this item's outputs are empty, so later items keep their places.
            for (int output = 0; output < Params.Output.Count; ++output)
            {
                DA.SetData(output, null);
            }
        }

        protected override void AfterSolveInstance()
        {
            foreach (Job dropped in jobs.Where(j => j != null).Except(solving))
            {
                Drop(dropped);
            }
            jobs = solving;
            Message = Status() ?? Message;
            Watch(OnPingDocument());
        }

        public override void RemovedFromDocument(GH_Document document)
        {
            DropAll();
            Watch(null);
            base.RemovedFromDocument(document);
        }

        public override void DocumentContextChanged(GH_Document document, GH_DocumentContext context)
        {
            if (context == GH_DocumentContext.Close)
            {
                DropAll();
                Watch(null);
            }
            base.DocumentContextChanged(document, context);
        }

        private void DropAll()
        {
            foreach (Job job in jobs.Concat(solving).Where(j => j != null).Distinct())
            {
                Drop(job);
            }
            jobs = new List<Job>();
            solving = new List<Job>();
        }

        private Job Start(string key, TRequest request)
        {
            var job = new Job { Key = key };
            CancellationToken cancel = job.Cancel.Token;
            job.Task = job.Outcome.Task;
            job.Run = () => Work(request, text => Progressed(job, text), cancel);
            ++jobsStarted;
            // Never on the worker itself: InvokeOnUiThread may wait for the UI thread.
            job.Task.ContinueWith(_ => RhinoApp.InvokeOnUiThread(new Action(() => Finished(job))), TaskScheduler.Default);
            lock (slotGate)
            {
                if (runningTasks < Slots)
                {
                    ++runningTasks;
                    Launch(job);
                }
                else
                {
                    waiting.Enqueue(job);
                }
            }
            return job;
        }

        /// <summary>Runs the job's work on a task; when it ends, the next waiting job that is still
        /// wanted takes its slot.</summary>
        private void Launch(Job job)
        {
            Task.Run(() =>
            {
                Job next = job;
                while (next != null)
                {
                    Job current = next;
                    if (current.Cancel.IsCancellationRequested)
                    {
                        Interlocked.Increment(ref jobsSkipped);
                        current.Outcome.TrySetCanceled();
                    }
                    else
                    {
                        try
                        {
                            BackgroundGate.Pass(current.Cancel.Token);
                            current.Outcome.TrySetResult(current.Run());
                        }
                        catch (OperationCanceledException) when (current.Cancel.IsCancellationRequested)
                        {
                            current.Outcome.TrySetCanceled();
                        }
                        catch (Exception error)
                        {
                            current.Outcome.TrySetException(error);
                        }
                    }
                    lock (slotGate)
                    {
                        next = waiting.Count > 0 ? waiting.Dequeue() : null;
                        if (next == null)
                        {
                            --runningTasks;
                        }
                    }
                }
            });
        }

        /// <summary>A task's progress (worker thread): the message, repainted at most every 100 ms.</summary>
        private void Progressed(Job job, string text)
        {
            job.Progress = text;
            long now = DateTime.UtcNow.Ticks;
            if (now - Interlocked.Read(ref lastProgressTicks) < ProgressIntervalMs * TimeSpan.TicksPerMillisecond
                || Interlocked.Exchange(ref progressPosted, 1) == 1)
            {
                return;
            }
            Interlocked.Exchange(ref lastProgressTicks, now);
            Task.Run(() => RhinoApp.InvokeOnUiThread(new Action(() =>
            {
                Interlocked.Exchange(ref progressPosted, 0);
                if (!job.Dropped && OnPingDocument() != null)
                {
                    Message = Status() ?? Message;
                    OnDisplayExpired(true);
                }
            })));
        }

        /// <summary>A task ended (UI thread): a solution shows it if an item still asks for it.</summary>
        private void Finished(Job job)
        {
            if (job.Dropped)
            {
                return;
            }
            Message = Status() ?? Message;
            OnDisplayExpired(true);
            if (jobs.Contains(job) && !job.Shown && !job.ShowRequested)
            {
                job.ShowRequested = true;
                ScheduleSolution();
            }
        }

        /// <summary>Asks for a solution that solves this component again (UI thread): for the
        /// results of its jobs, or (PrintSolidComponent) of other work of its own.</summary>
        protected void ScheduleSolution()
        {
            GH_Document document = OnPingDocument();
            if (document == null || scheduled)
            {
                return;
            }
            Watch(document);
            scheduled = true;
            document.ScheduleSolution(1, doc =>
            {
                scheduled = false;
                ExpireSolution(false);
            });
        }

        private void Watch(GH_Document document)
        {
            if (watched == document)
            {
                return;
            }
            if (watched != null)
            {
                watched.SolutionStart -= OnSolutionStart;
                watched.SolutionEnd -= OnSolutionEnd;
            }
            watched = document;
            scheduled = false;
            if (watched != null)
            {
                watched.SolutionStart += OnSolutionStart;
                watched.SolutionEnd += OnSolutionEnd;
            }
        }

        private void OnSolutionStart(object sender, GH_SolutionEventArgs e)
        {
            if (scheduled)
            {
                // Another solution came first: Grasshopper dropped the schedule and its callback.
                scheduled = false;
                erased = true;
            }
        }

        private void OnSolutionEnd(object sender, GH_SolutionEventArgs e)
        {
            if (!erased)
            {
                return;
            }
            erased = false;
            if (jobs.Any(j => j != null && j.Task.IsCompleted && !j.Shown) || WaitingToShow())
            {
                ScheduleSolution();
            }
        }

        /// <summary>Whether work other than the jobs waits for a solution to show it.</summary>
        protected virtual bool WaitingToShow() => false;

        /// <summary>Cancels a job and releases its result once the task is over (UI thread).</summary>
        private void Drop(Job job)
        {
            if (job.Dropped)
            {
                return;
            }
            job.Dropped = true;
            ++jobsDropped;
            job.Cancel.Cancel();
            if (job.Task.IsCompleted)
            {
                Released(job);
                return;
            }
            Interlocked.Increment(ref pendingReleases);
            job.Task.ContinueWith(_ => RhinoApp.InvokeOnUiThread(new Action(() =>
            {
                Released(job);
                Interlocked.Decrement(ref pendingReleases);
            })), TaskScheduler.Default);
        }

        private void Released(Job job)
        {
            if (job.Task.Status == TaskStatus.RanToCompletion)
            {
                Release(job.Task.Result);
            }
            job.Cancel.Dispose();
        }

        /// <summary>The component's message: what is still running, or nothing.</summary>
        private string Status()
        {
            List<Job> running = jobs.Concat(solving).Where(j => j != null && !j.Task.IsCompleted).Distinct().ToList();
            return running.Count == 0 ? null
                : running.Count == 1 ? running[0].Progress
                : running.Count + " running";
        }
    }
}
